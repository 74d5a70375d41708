"""Coral reef islands from sketches (thesis §2.4)."""

import os

import numpy as np

from . import _atoll
from .scene import _to_json

#: A generated island: the engine's result type, bound once (native/python/island_result.cpp).
#: Arrays are (ny, nx): row j is the world-Y index, column i the world-X index. height (float32,
#: terrain height [m]), regions (uint8, atoll.REGIONS), coral (float32, coral thickness above the
#: subsided terrain [m]), xtilde (float32, x~ of eq. 2.1); origin, cell_size, water_level, center
#: [m]; positions(). The arrays are views of the island; it pickles.
Island = _atoll.Island


def generate_island(scene: dict | str, job: _atoll.Job | None = None) -> _atoll.Island:
    """Generates the island of a scene (a dict, or JSON text). Raises SceneError on bad input.

    ``job`` (an ``atoll.Job``) lets another thread read progress and cancel; the GIL is released.
    """
    return _atoll.generate_island(_to_json(scene), job)


def heightfield_mesh(island: _atoll.Island) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (nx*ny, 3) float32 and quads ((nx-1)*(ny-1), 4) int32, counter-clockwise seen from +Z.

    Vertex k = j * nx + i sits at the sample (i, j) and its height.
    """
    ny, nx = island.height.shape
    xs, ys = island.positions()
    vertices = np.empty((ny * nx, 3), dtype=np.float32)
    vertices[:, 0] = xs.ravel()
    vertices[:, 1] = ys.ravel()
    vertices[:, 2] = island.height.ravel()
    k = np.arange(ny * nx, dtype=np.int32).reshape(ny, nx)
    quads = np.stack([k[:-1, :-1], k[:-1, 1:], k[1:, 1:], k[1:, :-1]], axis=-1).reshape(-1, 4)
    return vertices, quads


def write_outputs(island: _atoll.Island, folder: str | os.PathLike, stem: str = "island") -> dict[str, str]:
    """Writes <folder>/<stem>.exr (fields), .png (preview) and .ply (mesh); returns their paths."""
    return _atoll.write_island_files(island, str(folder), stem)
