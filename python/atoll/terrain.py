"""Terrain-wide tools: VDB volumes (OpenVDB), sky exposure and mesh heights (Embree ray queries)."""

import os

import numpy as np

from . import _atoll


def write_height_vdb(island, path, voxel_size=None, bottom=None):
    """Writes the ground under an island as a sparse VDB 'density' grid (1 inside, 0 outside).

    voxel_size defaults to the larger cell size [m]; bottom defaults to 1 voxel under the lowest sample [m].
    """
    voxel = float(voxel_size if voxel_size is not None else max(island.cell_size))
    floor = float(bottom if bottom is not None else float(island.height.min()) - voxel)
    _atoll.write_height_vdb(island.height, island.origin, island.cell_size, os.fspath(path), voxel, floor)
    return os.fspath(path)


def vdb_summary(path):
    """List of {name, active_voxels, bbox_min, bbox_max} for the grids of a VDB file."""
    return _atoll.vdb_summary(os.fspath(path))


def sky_exposure(island, rays=32, seed=0):
    """(ny, nx) float32: cosine-weighted fraction of the sky visible from each sample, in [0, 1]."""
    return _atoll.sky_exposure(island.height, island.origin, island.cell_size, int(rays), int(seed))


def _pair(value, name, positive):
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise _atoll.InputError(f"{name}: must be two numbers, got {value!r}") from None
    limit = _atoll.LIMITS["max_length" if positive else "world_extent"]
    for index, v in enumerate((a, b)):
        if not (abs(v) <= limit) or (positive and not v > 0.0):
            what = f"positive, at most {limit:g} m" if positive else f"finite, within {limit:g} m"
            raise _atoll.InputError(f"{name}[{index}]: must be {what}, got {v}")
    return a, b


def sample_mesh_heights(vertices, triangles, origin, cell_size, shape, missing=float("nan")):
    """(ny, nx) float32: the height [m] of the highest surface of a triangle mesh over each sample
    of a grid (sample (i, j) at origin + (i * dx, j * dy)), what a ray cast straight down from
    above meets first (either side of a triangle); ``missing`` where the vertical misses the mesh.

    ``vertices``: (n, 3) world positions [m]; ``triangles``: (m, 3) vertex indices; ``shape``:
    (ny, nx). Embree ray queries in the engine, on all cores, with the GIL released; the result
    does not depend on the thread count. Raises SceneError (a ValueError) naming the argument.
    """
    limits = _atoll.LIMITS
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3:
        raise _atoll.InputError(f"vertices: must be an (n, 3) array, got shape {v.shape}")
    if len(v) == 0:
        raise _atoll.InputError("vertices: the mesh has no vertices")
    bad = ~np.isfinite(v).all(axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        raise _atoll.InputError(f"vertices: vertex {k} is not finite ({v[k].tolist()})")
    if np.abs(v).max() > limits["world_extent"]:
        k = int(np.argmax(np.abs(v).max(axis=1)))
        raise _atoll.InputError(f"vertices: vertex {k} lies beyond {limits['world_extent']:g} m ({v[k].tolist()})")
    t = np.asarray(triangles)
    if t.ndim != 2 or t.shape[1] != 3:
        raise _atoll.InputError(f"triangles: must be an (m, 3) array, got shape {t.shape}")
    if len(t) == 0:
        raise _atoll.InputError("triangles: the mesh has no triangles")
    if not np.issubdtype(t.dtype, np.integer):
        raise _atoll.InputError(f"triangles: must hold vertex indices (integers), got {t.dtype}")
    if len(t) > limits["mesh_triangles"]:
        raise _atoll.InputError(f"triangles: {len(t):,} triangles, at most {limits['mesh_triangles']:,}")
    if t.min() < 0 or t.max() >= len(v):
        bad_value = int(t.min()) if t.min() < 0 else int(t.max())
        raise _atoll.InputError(f"triangles: index {bad_value} is not a vertex (0 to {len(v) - 1})")
    origin = _pair(origin, "origin", positive=False)
    cell_size = _pair(cell_size, "cell_size", positive=True)
    try:
        ny, nx = (int(s) for s in shape)
    except (TypeError, ValueError):
        raise _atoll.InputError(f"shape: must be two sample counts (ny, nx), got {shape!r}") from None
    if not (1 <= nx <= limits["grid_side"] and 1 <= ny <= limits["grid_side"]) or nx * ny > limits["grid_samples"]:
        raise _atoll.InputError(f"shape: ({ny}, {nx}) samples; 1 to {limits['grid_side']} per side")
    return _atoll.sample_mesh_heights(v.astype(np.float32), t.astype(np.uint32), origin, cell_size, (ny, nx), float(missing))
