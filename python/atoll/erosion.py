"""Particle erosion (thesis ch. 5) on height fields, layered stacks, density and binary voxels
and implicit terrains, in air and under water, guided by flow fields (docs/erosion.md)."""

import json
import os
from dataclasses import dataclass, field

import numpy as np

from . import _atoll
from .files import staged_files
from .scene import _to_json

#: Names of the built-in erosion presets (Table 5.1 of the thesis and §5.6.8's "multi").
EROSION_PRESETS = tuple(_atoll.erosion_preset_names())


def erosion_preset(name):
    """A built-in preset as a dict (data: presets/erosion/<name>.json)."""
    return json.loads(_atoll.erosion_preset_json(name))


def resolve_erosion(scene):
    """The preset of a scene's "erosion" section with its overrides applied, validated."""
    return json.loads(_atoll.resolve_erosion_scene(_to_json(scene)))


@dataclass(frozen=True)
class ErosionResult:
    """What an erosion run produced. Height-based representations fill height/erosion/deposition
    ((ny, nx) float32 [m]); volumetric ones fill density/voxel_erosion/voxel_deposition
    ((nz, ny, nx) float32, fractions of a voxel); the "mesh" representation fills
    vertex_erosion/vertex_deposition (per vertex of mesh_vertices [m]). Every run has a triangle
    mesh of its surface."""

    preset: str
    representation: str
    report: dict  #: detached, deposited, suspended, lost, not_applied, volume_before/after [m^3], counts, balanced
    scene: dict  #: the resolved erosion parameters
    height: np.ndarray = None
    erosion: np.ndarray = None
    deposition: np.ndarray = None
    origin: tuple = None
    cell_size: tuple = None
    density: np.ndarray = None
    voxel_erosion: np.ndarray = None
    voxel_deposition: np.ndarray = None
    voxel_material: np.ndarray = None  #: hardness per voxel (1 = reference rock), when the terrain has one
    voxel_origin: tuple = None
    voxel_size: float = None
    mesh_vertices: np.ndarray = None
    mesh_faces: np.ndarray = None
    vertex_erosion: np.ndarray = None     #: "mesh" representation: how far each vertex moved in [m]
    vertex_deposition: np.ndarray = None  #: and out [m]
    trajectories: list = field(default_factory=list)

    @property
    def height_based(self):
        return self.height is not None

    @property
    def mesh_based(self):
        return self.vertex_erosion is not None


def erode(scene, height=None, origin=None, cell_size=None, job=None, threads=0, mesh=None):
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
    if height is not None:
        height = np.ascontiguousarray(height, dtype=np.float32)
        if not np.isfinite(height).all():
            raise _atoll.InputError("height: contains NaN or infinite values")
    vertices = faces = None
    if mesh is not None:
        vertices, faces = mesh
        vertices = np.ascontiguousarray(vertices, dtype=np.float32)
        faces = np.ascontiguousarray(faces, dtype=np.int64)
        if not np.isfinite(vertices).all():
            raise _atoll.InputError("mesh: vertices contain NaN or infinite values")
    d = _atoll.erode(
        _to_json(scene),
        height,
        tuple(origin) if origin is not None else (0.0, 0.0),
        tuple(cell_size) if cell_size is not None else (1.0, 1.0),
        job,
        int(threads),
        vertices,
        faces,
    )
    d["scene"] = json.loads(d["scene"])
    for key in ("origin", "cell_size", "voxel_origin"):
        if d[key] is not None:
            d[key] = tuple(d[key])
    return ErosionResult(**d)


def write_erosion_outputs(result, folder, stem="eroded"):
    """Height-based results: <stem>.exr (height, erosion, deposition) and <stem>.ply; volumetric
    results: <stem>.vdb (grids density, erosion, deposition, and material where the terrain has
    one) and <stem>.ply; mesh results:
    <stem>.ply with per-vertex erosion and deposition [m]. Returns the paths."""
    folder = os.fspath(folder)
    base = os.path.join(folder, stem)
    paths = {}
    with staged_files(folder) as out:
        if result.height_based:
            paths["exr"] = base + ".exr"
            channels = [("height", result.height), ("erosion", result.erosion), ("deposition", result.deposition)]
            _atoll.write_height_exr(out.stage(stem + ".exr"), channels, result.origin, result.cell_size)
        elif result.density is not None:
            paths["vdb"] = base + ".vdb"
            _atoll.write_density_vdb(
                result.density, result.voxel_erosion, result.voxel_deposition, result.voxel_origin, result.voxel_size,
                out.stage(stem + ".vdb"), result.voxel_material,
            )
        paths["ply"] = base + ".ply"
        attributes = {}
        if result.mesh_based:
            attributes = {"erosion": result.vertex_erosion, "deposition": result.vertex_deposition}
        _atoll.write_mesh_ply(out.stage(stem + ".ply"), result.mesh_vertices, result.mesh_faces, attributes)
    return paths
