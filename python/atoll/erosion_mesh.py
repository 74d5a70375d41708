"""An erosion result as one mesh with per-vertex attributes (world coordinates), checked and ready
for a 3D tool to write: the eroded height grid, the moved mesh of the "mesh" representation, or
the iso-surface of a volumetric terrain (whose VDB file holds the volume).
"""

import os
from dataclasses import dataclass, field

import numpy as np

from .mesh_grid import grid_mesh, nearest_sample, voxel_maximum

#: Per-vertex attributes every eroded mesh has: how much was removed and added there [m] (gross sums
#: over the run's changes).
EROSION_ATTRIBUTES = ("erosion", "deposition")
#: ... and their difference, deposition - erosion: the net change there [m], signed (+ built up, - worn).
NET_CHANGE_ATTRIBUTE = "net_change"
#: Every attribute an eroded mesh gets from the run.
RESULT_ATTRIBUTES = EROSION_ATTRIBUTES + (NET_CHANGE_ATTRIBUTE,)


class InsideOutError(ValueError):
    """A run would leave a mesh inside out (its enclosed volume not positive, or its sign flipped)."""


def enclosed_volume(vertices, faces, base=None):
    """The matter a triangle mesh holds [m³] by the divergence theorem with the field (0, 0, z - base):
    the sum over triangles of their mean height above *base* times their signed XY area. For a closed
    mesh with outward normals it is the enclosed volume, whatever *base*; for an open sheet facing
    up, the matter between it and the plane z = *base* (default: its lowest vertex). Negative: inside
    out."""
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(f) == 0:
        return 0.0
    base = float(v[:, 2].min()) if base is None else float(base)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    area_xy = 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    return float((((a[:, 2] + b[:, 2] + c[:, 2]) / 3.0 - base) * area_xy).sum())


def check_not_inside_out(before_vertices, faces, after_vertices):
    """Refuse a moved mesh (same faces) that is inside out: its volume (``enclosed_volume`` above the
    lowest vertex before the run) not positive, or of the other sign than before. Returns
    ``(volume_before, volume_after)`` [m³]; raises InsideOutError."""
    before = np.asarray(before_vertices, dtype=np.float64).reshape(-1, 3)
    base = float(before[:, 2].min()) if len(before) else 0.0
    v0 = enclosed_volume(before, faces, base)
    v1 = enclosed_volume(after_vertices, faces, base)
    if not np.isfinite(v1) or v1 <= 0.0 or (v0 > 0.0) != (v1 > 0.0):
        raise InsideOutError(
            f"the erosion would turn the mesh inside out (its volume {v0:.4g} m³ would become {v1:.4g} m³): "
            "nothing was changed; use a smaller particle radius, fewer particles or Scale to Terrain"
        )
    return v0, v1


def _with_net_change(attributes):
    attributes[NET_CHANGE_ATTRIBUTE] = (attributes["deposition"] - attributes["erosion"]).astype(np.float32)
    return attributes


@dataclass
class ErodedSurface:
    """A finished run as a mesh: nothing written anywhere yet."""

    height_based: bool
    world_vertices: np.ndarray  #: float64 (n, 3) [m]
    faces: np.ndarray  #: int (m, k) vertex indices
    attributes: dict  #: name -> flat array, one value per vertex (float32 or int32)
    same_topology: bool  #: the vertices are the source mesh's own, in its order (keep its data)
    vdb_path: str = None  #: the volume of a volumetric result
    trajectories: list = field(default_factory=list)  #: (n, 3) float64 particle paths [m]
    report: dict = field(default_factory=dict)
    representation: str = ""
    warnings: list = field(default_factory=list)  #: sentences about the run an artist should read


def _per_vertex(values, count):
    return np.asarray(values, dtype=np.float32) if values is not None else np.zeros(count, dtype=np.float32)


def eroded_surface(result, grid, paths=None, inherited=None, source_vertex_count=None, trajectories=False, source_vertices=None):
    """Check an ``atoll.ErosionResult`` and convert it into an ErodedSurface. Raises ValueError.

    *grid*: the ``mesh_grid.HeightGrid`` the run started from; *paths*: the files written for the
    result (``write_erosion_outputs``: a volumetric result needs its "vdb"); *inherited*: per-vertex
    attributes of the source mesh, ``{name: values}`` (one value per grid sample), carried over by
    nearest sample; *source_vertex_count*: the source mesh's vertex count (a result on its own grid
    keeps its topology); *trajectories*: keep the recorded particle paths; *source_vertices*: the
    world vertices (n, 3) a run of the "mesh" representation started from: a moved mesh that would
    be inside out is refused (InsideOutError).
    """
    paths = paths or {}
    inherited = inherited or {}
    report = dict(result.report)
    paths_kept = [np.asarray(t, dtype=np.float64) for t in (result.trajectories or []) if len(t) >= 2] if trajectories else []
    if result.vertex_erosion is not None:  # the mesh itself, moved
        vertices = np.asarray(result.mesh_vertices, dtype=np.float64).reshape(-1, 3)
        if not np.isfinite(vertices).all():
            raise ValueError("erosion result: non-finite mesh vertices")
        if source_vertex_count is not None and source_vertex_count != len(vertices):
            raise ValueError("erosion result: the mesh's vertex count changed while the erosion ran")
        if source_vertices is not None:
            check_not_inside_out(source_vertices, result.mesh_faces, vertices)
        attributes = {name: np.asarray(getattr(result, "vertex_" + name), dtype=np.float32) for name in EROSION_ATTRIBUTES}
        _with_net_change(attributes)
        return ErodedSurface(
            False,
            vertices,
            np.asarray(result.mesh_faces),
            attributes,
            True,
            trajectories=paths_kept,
            report=report,
            representation=result.representation,
        )
    if result.height is not None:
        height = np.asarray(result.height, dtype=np.float32)
        if height.ndim != 2 or not np.isfinite(height).all():
            raise ValueError(f"erosion result: bad height field {height.shape}")
        ny, nx = height.shape
        attributes = {}
        for name in EROSION_ATTRIBUTES:
            values = np.asarray(getattr(result, name), dtype=np.float32)
            if values.shape != (ny, nx):
                raise ValueError(f"erosion result: {name} has shape {values.shape}, expected {(ny, nx)}")
            attributes[name] = values.ravel()
        _with_net_change(attributes)
        world, quads = grid_mesh(height, tuple(result.origin), tuple(result.cell_size))
        same = grid.kind == "GRID" and grid.shape == (ny, nx) and source_vertex_count == nx * ny
        if not same and inherited:
            nearest = nearest_sample(grid, world[:, :2])
            for name, values in inherited.items():
                if len(values) == grid.height.size:
                    attributes.setdefault(name, values[nearest])
        if "height" in inherited:
            attributes["height"] = height.ravel()
        return ErodedSurface(
            True, world, quads, attributes, same, trajectories=paths_kept, report=report, representation=result.representation
        )
    vertices = np.asarray(result.mesh_vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(result.mesh_faces, dtype=np.int32).reshape(-1, 3)
    if not np.isfinite(vertices).all():
        raise ValueError("erosion result: non-finite mesh vertices")
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise ValueError("erosion result: mesh face index out of range")
    vdb = paths.get("vdb")
    if not vdb or not os.path.isfile(vdb):
        raise ValueError("erosion result: the engine wrote no VDB file for the volume")
    attributes = {}
    voxel = float(result.voxel_size)
    for name, grid3 in (("erosion", result.voxel_erosion), ("deposition", result.voxel_deposition)):
        if grid3 is not None and len(vertices):
            # a fraction of a voxel, as metres of the voxel's height
            attributes[name] = voxel_maximum(np.asarray(grid3, dtype=np.float32), result.voxel_origin, voxel, vertices) * voxel
        else:
            attributes[name] = _per_vertex(None, len(vertices))
    _with_net_change(attributes)
    if inherited and len(vertices):
        nearest = nearest_sample(grid, vertices[:, :2])
        for name, values in inherited.items():
            if len(values) == grid.height.size:
                attributes[name] = values[nearest]
        if "height" in inherited:
            attributes["height"] = vertices[:, 2].astype(np.float32)
    return ErodedSurface(
        False,
        vertices,
        faces,
        attributes,
        False,
        vdb_path=vdb,
        trajectories=paths_kept,
        report=report,
        representation=result.representation,
    )
