"""An island as the surfaces a 3D tool shows: its terrain mesh with one value of each field per
vertex, and the water plane over it, checked and laid out flat for fast bulk writes.
"""

from dataclasses import dataclass

import numpy as np

from .island import heightfield_mesh

#: Per-vertex fields of the terrain mesh: name -> dtype (``region`` holds atoll.REGIONS ids).
FIELDS = (("height", np.float32), ("region", np.int32), ("coral", np.float32), ("xtilde", np.float32))
#: The water plane reaches this many grid sizes beyond each side of the terrain, so that a
#: perspective view shows open sea, not its edge.
WATER_MARGIN = 0.5


@dataclass
class IslandSurface:
    """Everything a 3D tool needs to show an island, in world coordinates [m]."""

    nx: int
    ny: int
    vertices: np.ndarray  #: float32 (nx * ny, 3); vertex k = j * nx + i
    quads: np.ndarray  #: int32 ((nx - 1) * (ny - 1), 4), counter-clockwise seen from +Z
    attributes: dict  #: FIELDS name -> flat array, one value per vertex
    water_corners: np.ndarray  #: float32 (4, 3), counter-clockwise seen from +Z
    water_level: float
    photic_depth: float
    crest_start: float = 0.6  #: where the crest starts inside the reef band (fraction)
    peak: float = 0.0  #: highest ground [m]
    water_depth: float = 1.0  #: thickness of a water slab reaching below the deepest ground [m]


def island_surface(island, scene, vertices=None, quads=None):
    """Check an ``atoll.Island`` (and its mesh, by default ``heightfield_mesh(island)``) and lay it
    out as an IslandSurface; *scene* is the scene dict it was made from. Raises ValueError."""
    if vertices is None or quads is None:
        vertices, quads = heightfield_mesh(island)
    ny, nx = np.shape(island.height)
    n_vertices = nx * ny
    vertices = np.asarray(vertices, dtype=np.float32)
    quads = np.asarray(quads, dtype=np.int32)
    if vertices.shape != (n_vertices, 3):
        raise ValueError(f"heightfield_mesh: expected vertices of shape ({n_vertices}, 3), got {vertices.shape}")
    if quads.ndim != 2 or quads.shape[1] != 4:
        raise ValueError(f"heightfield_mesh: expected quads of shape (m, 4), got {quads.shape}")
    if quads.size and (quads.min() < 0 or quads.max() >= n_vertices):
        raise ValueError("heightfield_mesh: quad vertex index out of range")
    if not np.isfinite(vertices).all():
        raise ValueError("heightfield_mesh: non-finite vertex coordinates")
    attributes = {}
    sources = {"height": island.height, "region": island.regions, "coral": island.coral, "xtilde": island.xtilde}
    for name, dtype in FIELDS:
        values = np.asarray(sources[name])
        if values.shape != (ny, nx):
            raise ValueError(f"island.{name}: expected shape ({ny}, {nx}), got {values.shape}")
        attributes[name] = values.astype(dtype).ravel()

    water_level = float(island.water_level)
    x0, y0 = (float(v) for v in island.origin)
    dx, dy = (float(v) for v in island.cell_size)
    x1, y1 = x0 + dx * (nx - 1), y0 + dy * (ny - 1)
    mx, my = WATER_MARGIN * (x1 - x0), WATER_MARGIN * (y1 - y0)
    x0, y0, x1, y1 = x0 - mx, y0 - my, x1 + mx, y1 + my
    heights = attributes["height"]
    low = float(heights.min()) if heights.size else water_level
    peak = float(heights.max()) if heights.size else water_level
    water_depth = max(water_level - low, 0.0) + max(0.02 * (water_level - low), 1.0)
    water_corners = np.array(
        [[x0, y0, water_level], [x1, y0, water_level], [x1, y1, water_level], [x0, y1, water_level]], dtype=np.float32
    )
    coral = scene.get("island", {}).get("coral", {})
    return IslandSurface(
        nx=nx,
        ny=ny,
        vertices=vertices,
        quads=quads,
        attributes=attributes,
        water_corners=water_corners,
        water_level=water_level,
        photic_depth=float(coral.get("photic_depth", 30.0)),
        crest_start=float(coral.get("crest_start", 0.6)),
        peak=peak,
        water_depth=water_depth,
    )
