"""Particle erosion (thesis ch. 5) on height fields, layered stacks, density and binary voxels
and implicit terrains, in air and under water, guided by flow fields (docs/erosion.md)."""

import json
import os

import numpy as np

from . import _atoll
from .scene import _given_grid, _to_json

#: Names of the built-in erosion presets (Table 5.1 of the thesis and §5.6.8's "multi").
EROSION_PRESETS = tuple(_atoll.erosion_preset_names())


def erosion_preset(name: str) -> dict:
    """A built-in preset as a dict (data: presets/erosion/<name>.json)."""
    return json.loads(_atoll.erosion_preset_json(name))


def resolve_erosion(scene: dict | str) -> dict:
    """The preset of a scene's "erosion" section with its overrides applied, validated."""
    return json.loads(_atoll.resolve_erosion_scene(_to_json(scene)))


#: What an erosion run produced: the engine's result type, bound once (native/python/erosion_result.cpp).
#: Height-based representations fill height/erosion/deposition ((ny, nx) float32 [m]); volumetric
#: ones fill density/voxel_erosion/voxel_deposition ((nz, ny, nx) float32, fractions of a voxel);
#: the "mesh" representation fills vertex_erosion/vertex_deposition (per vertex of mesh_vertices
#: [m]). Every run has a triangle mesh of its surface. Its arrays are views of the result; it pickles.
ErosionResult = _atoll.ErosionResult


def erode(
    scene: dict | str,
    height: np.ndarray | None = None,
    origin: tuple[float, float] | None = None,
    cell_size: tuple[float, float] | None = None,
    job: _atoll.Job | None = None,
    threads: int = 0,
    mesh: tuple[np.ndarray, np.ndarray] | None = None,
) -> _atoll.ErosionResult:
    """Runs the "erosion" section of a scene (a dict or JSON text).

    ``height`` (float32 (ny, nx), with ``origin`` and ``cell_size`` in metres) replaces the
    preset's initial terrain: an Atoll island, or any mesh sampled to a grid. ``job`` (an
    ``atoll.Job``) gives progress and cancellation from another thread; the GIL is released.
    ``threads`` caps the worker threads (0: all cores); the result is the same for any value.
    ``mesh`` ((n, 3) vertices [m], (m, 3) triangle indices) is the terrain of the "mesh"
    representation: any closed mesh with outward normals, or an open one facing up; its
    vertices move, its topology stays.
    Raises SceneError naming the bad field, atoll.Cancelled when cancelled.
    """
    height, origin, cell_size = _given_grid(height, origin, cell_size)
    vertices = faces = None
    if mesh is not None:
        vertices, faces = mesh
        vertices = np.ascontiguousarray(vertices, dtype=np.float32)
        faces = np.ascontiguousarray(faces, dtype=np.int64)
        if not np.isfinite(vertices).all():
            raise _atoll.InputError("mesh: vertices contain NaN or infinite values")
    return _atoll.erode(_to_json(scene), height, origin, cell_size, job, int(threads), vertices, faces)


def write_erosion_outputs(result: _atoll.ErosionResult, folder: str | os.PathLike, stem: str = "eroded") -> dict[str, str]:
    """Writes an ErosionResult as the CLI does, all files or none: height-based results
    <stem>.exr (height, erosion, deposition), volumetric ones <stem>.vdb (grids density, erosion,
    deposition, and material where the terrain has one); every result <stem>.ply (mesh results
    with per-vertex erosion and deposition [m]) and <stem>.erosion.json (the resolved section).
    Returns the paths by kind: {"exr" or "vdb", "ply", "json"}."""
    paths = _atoll.write_erosion_files(result, os.fspath(folder), stem)
    kinds = {".exr": "exr", ".vdb": "vdb", ".ply": "ply", ".json": "json"}
    return {kinds[os.path.splitext(p)[1]]: p for p in paths}
