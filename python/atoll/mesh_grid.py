"""Meshes as height grids, and height grids as meshes (world coordinates, metres).

A mesh whose vertices already form a regular XY grid (an Atoll island's) is read as it is
(``regular_grid``); any other is sampled from above (``sample_mesh``: the engine casts rays
down with Embree). Also what turning an erosion result back into a mesh needs: a grid's own
mesh, the grid sample nearest to points, the largest voxel value around points.
"""

from dataclasses import dataclass

import numpy as np

#: Samples along the longer side of a mesh sampled from above when no resolution is given.
DEFAULT_SAMPLES = 256


class MeshGridError(ValueError):
    """A mesh cannot be read as a terrain; the message names the mesh and the problem."""


@dataclass
class HeightGrid:
    """A height field read from a mesh (world coordinates)."""

    height: np.ndarray  #: float32 (ny, nx) [m]
    origin: tuple  #: (x0, y0) of sample [0, 0] [m]
    cell_size: tuple  #: (dx, dy) [m]
    kind: str  #: 'GRID': vertex k = j * nx + i is sample (i, j); 'SAMPLED': from above; 'MESH': no samples

    @property
    def shape(self):
        return self.height.shape


def checked_matrix(matrix, name):
    """A 4x4 object-to-world matrix as float64; refuses a non-finite one."""
    m = np.asarray(matrix, dtype=np.float64)
    if m.shape != (4, 4) or not np.isfinite(m).all():
        raise MeshGridError(f"Object '{name}' has a non-finite transform")
    return m


def to_world(points, matrix):
    """(n, 3) points through a 4x4 matrix."""
    return np.asarray(points, dtype=np.float64) @ matrix[:3, :3].T + matrix[:3, 3]


def to_local(points, matrix):
    """(n, 3) world points into the space of a 4x4 object-to-world matrix."""
    try:
        inverse = np.linalg.inv(matrix)
    except np.linalg.LinAlgError:
        raise MeshGridError("the object's transform cannot be inverted (a scale of 0?)") from None
    return np.asarray(points, dtype=np.float64) @ inverse[:3, :3].T + inverse[:3, 3]


def surface_positions(local, matrix, face_count, name):
    """World positions (n, 3) of a mesh's vertices (*local*, in the object's space) that can be a
    terrain: not empty, with faces, finite, with an extent in X and Y. Raises MeshGridError."""
    local = np.asarray(local, dtype=np.float64).reshape(-1, 3)
    if len(local) == 0:
        raise MeshGridError(f"Mesh '{name}' is empty: erosion needs a surface")
    if face_count == 0:
        raise MeshGridError(f"Mesh '{name}' has no faces: erosion needs a surface, not only points or edges")
    bad = ~np.isfinite(local).all(axis=1)
    if bad.any():
        raise MeshGridError(f"Mesh '{name}' has a non-finite coordinate (NaN or infinity) at vertex {int(np.argmax(bad))}")
    world = to_world(local, checked_matrix(matrix, name))
    if not np.isfinite(world).all():
        raise MeshGridError(f"Mesh '{name}' has non-finite world coordinates (check its transform)")
    if np.ptp(world[:, 0]) <= 0.0 or np.ptp(world[:, 1]) <= 0.0:
        raise MeshGridError(f"Mesh '{name}' has no extent in world X or Y: erosion needs a terrain seen from above")
    return world


def regular_grid(world):
    """``(nx, ny, origin, cell_size, heights (ny, nx))`` if vertex k = j * nx + i lies at
    ``origin + (i * dx, j * dy)`` (dx, dy > 0), as an Atoll island's does; else None."""
    n = len(world)
    if n < 4:
        return None
    x, y = world[:, 0], world[:, 1]
    extent = max(float(np.ptp(x)), float(np.ptp(y)))
    off_row = np.nonzero(np.abs(y - y[0]) > 1e-6 * extent)[0]
    if len(off_row) == 0:
        return None
    nx = int(off_row[0])
    if nx < 2 or n % nx:
        return None
    ny = n // nx
    if ny < 2:
        return None
    g = world.reshape(ny, nx, 3)
    x0, y0 = float(g[0, 0, 0]), float(g[0, 0, 1])
    dx = (float(g[0, -1, 0]) - x0) / (nx - 1)
    dy = (float(g[-1, 0, 1]) - y0) / (ny - 1)
    if not (dx > 0.0 and dy > 0.0):
        return None
    tolerance = 1e-3 * min(dx, dy)
    if np.abs(g[:, :, 0] - (x0 + dx * np.arange(nx))[None, :]).max() > tolerance:
        return None
    if np.abs(g[:, :, 1] - (y0 + dy * np.arange(ny))[:, None]).max() > tolerance:
        return None
    return nx, ny, (x0, y0), (dx, dy), g[:, :, 2]


def grid_placement(world, scene_text=None):
    """The HeightGrid of a mesh whose world vertices form a regular grid, or None. With the scene
    (JSON text) of the Atoll island the mesh was made from, the origin and cell size are the
    engine's own, in double precision, when that island's grid is the one detected."""
    grid = regular_grid(world)
    if grid is None:
        return None
    nx, ny, origin, cell_size, heights = grid
    if scene_text is not None:
        origin, cell_size = _island_placement(str(scene_text), nx, ny, origin, cell_size)
    return HeightGrid(np.ascontiguousarray(heights, dtype=np.float32), origin, cell_size, "GRID")


def _island_placement(scene_text, nx, ny, origin, cell_size):
    from ._atoll import island_grid

    try:
        gx, gy, g_origin, g_cell = island_grid(scene_text)
    except Exception:  # a stored scene this engine no longer reads: keep the detected grid
        return origin, cell_size
    if (int(gx), int(gy)) != (nx, ny):
        return origin, cell_size
    g_origin = tuple(float(v) for v in g_origin)
    g_cell = tuple(float(v) for v in g_cell)
    if max(abs(a - b) for a, b in zip(g_origin, origin, strict=False)) > 1e-3 * min(cell_size) or max(
        abs(a - b) for a, b in zip(g_cell, cell_size, strict=False)
    ) > 1e-6 * min(cell_size):
        return origin, cell_size
    return g_origin, g_cell


def grid_over_bounds(low, high, resolution):
    """``(nx, ny, origin, cell_size)`` of a square-celled grid over the XY box *low*..*high*,
    *resolution* samples along its longer side (2 to atoll.LIMITS["grid_side"])."""
    from ._atoll import LIMITS

    (x0, y0), (x1, y1) = low[:2], high[:2]
    resolution = int(resolution)
    if resolution < 2 or resolution > LIMITS["grid_side"]:
        raise MeshGridError(f"Resolution {resolution}: use 2 to {LIMITS['grid_side']} samples along the longer side")
    cell = max(x1 - x0, y1 - y0) / (resolution - 1)
    nx = max(2, int(round((x1 - x0) / cell)) + 1)
    ny = max(2, int(round((y1 - y0) / cell)) + 1)
    return nx, ny, (float(x0), float(y0)), (float(cell), float(cell))


def sample_mesh(vertices, triangles, resolution=DEFAULT_SAMPLES, name="mesh"):
    """A mesh (world vertices (n, 3), triangles (m, 3)) sampled from above on a square-celled grid
    over its XY bounds, *resolution* samples along the longer side: the height of its highest
    surface over each sample (``atoll.sample_mesh_heights``). Samples where the vertical misses the
    surface (holes, outside a non-rectangular outline) take the lowest height of the mesh."""
    from .terrain import sample_mesh_heights

    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    if len(vertices) == 0 or len(triangles) == 0:
        raise MeshGridError(f"Mesh '{name}' has no faces to sample")
    if not np.isfinite(vertices).all():
        raise MeshGridError(f"Mesh '{name}' has non-finite coordinates")
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    nx, ny, origin, cell = grid_over_bounds(low, high, resolution)
    heights = sample_mesh_heights(vertices, triangles, origin, cell, (ny, nx))
    hit = np.isfinite(heights)
    if not hit.any():
        raise MeshGridError(f"Mesh '{name}': no ray from above hit its surface")
    heights[~hit] = float(low[2])
    return HeightGrid(heights, origin, cell, "SAMPLED")


def mesh_placeholder_grid(world):
    """The HeightGrid of a run on the mesh itself: no samples, the mesh's XY box and its mean spacing."""
    lo = world.min(axis=0)
    spacing = max(float(np.ptp(world[:, 0]) + np.ptp(world[:, 1])) / (2.0 * max(np.sqrt(len(world)), 1.0)), 1e-6)
    return HeightGrid(np.zeros((1, 1), dtype=np.float32), (float(lo[0]), float(lo[1])), (spacing, spacing), "MESH")


def grid_mesh(height, origin, cell_size):
    """World vertices (nx*ny, 3) float64 and quads ((nx-1)*(ny-1), 4) int32 of a height grid;
    vertex k = j * nx + i, quads counter-clockwise seen from +Z."""
    ny, nx = height.shape
    xs = origin[0] + cell_size[0] * np.arange(nx)
    ys = origin[1] + cell_size[1] * np.arange(ny)
    gx, gy = np.meshgrid(xs, ys)
    vertices = np.column_stack([gx.ravel(), gy.ravel(), np.asarray(height, dtype=np.float64).ravel()])
    k = np.arange(nx * ny, dtype=np.int32).reshape(ny, nx)
    quads = np.stack([k[:-1, :-1], k[:-1, 1:], k[1:, 1:], k[1:, :-1]], axis=-1).reshape(-1, 4)
    return vertices, quads


def nearest_sample(grid, world_xy):
    """Index j * nx + i of the grid sample nearest each (x, y)."""
    ny, nx = grid.shape
    i = np.clip(np.rint((world_xy[:, 0] - grid.origin[0]) / grid.cell_size[0]), 0, nx - 1).astype(np.int64)
    j = np.clip(np.rint((world_xy[:, 1] - grid.origin[1]) / grid.cell_size[1]), 0, ny - 1).astype(np.int64)
    return j * nx + i


def voxel_maximum(grid3, origin, voxel, points):
    """Largest value of the 8 voxels around each point (a (nz, ny, nx) grid, centres at origin + k*voxel)."""
    nz, ny, nx = grid3.shape
    f = (points - np.asarray(origin, dtype=np.float64)) / float(voxel)
    base = np.floor(f).astype(np.int64)
    best = np.zeros(len(points), dtype=np.float32)
    for dz in (0, 1):
        for dy in (0, 1):
            for dx in (0, 1):
                i = np.clip(base[:, 0] + dx, 0, nx - 1)
                j = np.clip(base[:, 1] + dy, 0, ny - 1)
                k = np.clip(base[:, 2] + dz, 0, nz - 1)
                best = np.maximum(best, grid3[k, j, i])
    return best


def resample_grid(height, origin, cell_size, new_cell):
    """A height grid resampled (bilinear) on square cells of *new_cell* [m] over the same XY extent:
    ``(heights (ny', nx') float32, cell_size (c, c))``, sample [0, 0] staying at *origin*. The last
    row and column may stop short of the old extent's far side by less than a cell."""
    from ._atoll import LIMITS

    height = np.asarray(height, dtype=np.float64)
    ny, nx = height.shape
    new_cell = float(new_cell)
    if not (new_cell > 0.0) or not np.isfinite(new_cell):
        raise MeshGridError(f"cell size {new_cell} m: must be a positive length")
    width, depth = (nx - 1) * float(cell_size[0]), (ny - 1) * float(cell_size[1])
    mx, my = int(np.floor(width / new_cell + 1e-9)) + 1, int(np.floor(depth / new_cell + 1e-9)) + 1
    mx, my = max(2, mx), max(2, my)
    if max(mx, my) > LIMITS["grid_side"] or mx * my > LIMITS["grid_samples"]:
        raise MeshGridError(
            f"cell size {new_cell:.3g} m makes a grid of {mx} x {my} samples over the {width:.4g} x {depth:.4g} m terrain, "
            f"at most {LIMITS['grid_side']} along a side and {LIMITS['grid_samples']:,} in all"
        )
    fx = np.clip(np.arange(mx) * new_cell / float(cell_size[0]), 0.0, nx - 1)
    fy = np.clip(np.arange(my) * new_cell / float(cell_size[1]), 0.0, ny - 1)
    ix = np.minimum(np.floor(fx).astype(np.int64), nx - 2)
    iy = np.minimum(np.floor(fy).astype(np.int64), ny - 2)
    tx, ty = (fx - ix)[None, :], (fy - iy)[:, None]
    h00, h10 = height[np.ix_(iy, ix)], height[np.ix_(iy, ix + 1)]
    h01, h11 = height[np.ix_(iy + 1, ix)], height[np.ix_(iy + 1, ix + 1)]
    out = (h00 * (1 - tx) + h10 * tx) * (1 - ty) + (h01 * (1 - tx) + h11 * tx) * ty
    return np.ascontiguousarray(out, dtype=np.float32), (new_cell, new_cell)


def grid_cell_for(cells, extent):
    """The square cell [m] that puts ``cells[0]`` x ``cells[1]`` samples over an (x, y) *extent* [m]
    (the larger of the two spacings, so that neither count is exceeded)."""
    cx, cy = int(cells[0]), int(cells[1])
    if cx < 2 or cy < 2:
        raise MeshGridError(f"cells {list(cells)}: at least 2 samples along each side")
    return max(float(extent[0]) / (cx - 1), float(extent[1]) / (cy - 1))
