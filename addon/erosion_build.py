"""Erosion on the Blender side: bpy data -> plain erosion inputs, and results -> bpy data.

Two halves, so that the Erode operator can fail or be cancelled without touching the file:

* ``plan_erosion()`` reads the active mesh (an Atoll island's own grid, any regular
  XY grid, or any other mesh ray-cast from above at a chosen resolution), the flow
  strokes and the parameters, validates everything and returns an ``ErosionPlan``
  holding plain ``ErosionInputs`` (numpy arrays and a scene dict). Nothing changes.
* ``apply_erosion()`` writes a finished run into bpy.data: for height-based
  representations the eroded mesh (the input's data replaced, or a new object
  "<name> Eroded") with POINT attributes ``erosion`` and ``deposition`` [m]; for the
  "mesh" representation (Terrain: Mesh Surface) the same mesh with its vertices moved,
  its faces, UVs and materials kept, and the same attributes; for
  volumetric ones a Volume object "<name> Volume" (the engine's VDB, a Principled
  Volume material reading ``density``) and the iso-surface mesh; optionally the
  particle trajectories as a curve "<name> Trajectories". New data-blocks are made
  first and removed again if anything fails, so an error leaves the file as it was.

See docs/erosion-addon.md for the choices made here.
"""

import json
import os
import re
import tempfile
from dataclasses import dataclass, field

import bpy
import numpy as np

from . import sketch
from .erosion_job import ErosionInputError, ErosionInputs, check_counts, erosion_scene

ISLAND_SCENE_PROPERTY = "atoll_scene"          # the island's scene JSON (scene_build.SCENE_PROPERTY)
EROSION_PROPERTY = "atoll_erosion"             # the scene dict of the run that made an object (JSON)
REPORT_PROPERTY = "atoll_erosion_report"       # its mass balance (JSON)
WATER_LEVEL_PROPERTY = "atoll_water_level"     # water level carried over to eroded objects [m]
SOURCE_PROPERTY = "atoll_eroded_from"          # name of the object an eroded object came from
VOLUME_MATERIAL_NAME = "Atoll Eroded Volume"
EROSION_ATTRIBUTES = ("erosion", "deposition")
DEFAULT_SAMPLES = 256       # samples along the longer side of a non-grid mesh with resolution "auto"
MAX_SAMPLES = 4096
_SUFFIX = {"NEW": " Eroded", "VOLUME": " Volume", "TRAJECTORIES": " Trajectories"}


# --------------------------------------------------------------------------------------
# Reading the terrain
# --------------------------------------------------------------------------------------

@dataclass
class TerrainGrid:
    """A height field read from a mesh (world coordinates)."""

    height: np.ndarray  # float32 (ny, nx) [m]
    origin: tuple       # (x0, y0) [m]
    cell_size: tuple    # (dx, dy) [m]
    kind: str           # 'GRID': vertex k = j * nx + i is sample (i, j); 'SAMPLED': ray-cast from above

    @property
    def shape(self):
        return self.height.shape


def _matrix(obj):
    m = np.array(obj.matrix_world, dtype=np.float64)
    if not np.isfinite(m).all():
        raise ErosionInputError(f"Object '{obj.name}' has a non-finite transform")
    return m


def mesh_positions(mesh):
    """Vertex positions of a mesh in its own space, (n, 3) float64."""
    flat = np.zeros(len(mesh.vertices) * 3, dtype=np.float32)
    if len(flat):
        mesh.vertices.foreach_get("co", flat)
    return flat.reshape(-1, 3).astype(np.float64)


def _to_world(points, m):
    return points @ m[:3, :3].T + m[:3, 3]


def _to_local(points, m):
    try:
        inverse = np.linalg.inv(m)
    except np.linalg.LinAlgError:
        raise ErosionInputError("the object's transform cannot be inverted (a scale of 0?)") from None
    return points @ inverse[:3, :3].T + inverse[:3, 3]


def check_mesh(obj):
    """Refuse meshes erosion cannot use; returns the world positions of the vertices."""
    if obj is None or obj.type != 'MESH':
        raise ErosionInputError(
            f"'{getattr(obj, 'name', obj)}' is not a mesh: select an Atoll island or another mesh")
    mesh = obj.data
    if len(mesh.vertices) == 0:
        raise ErosionInputError(f"Mesh '{obj.name}' is empty: erosion needs a surface")
    if len(mesh.polygons) == 0:
        raise ErosionInputError(f"Mesh '{obj.name}' has no faces: erosion needs a surface, not only points or edges")
    local = mesh_positions(mesh)
    bad = ~np.isfinite(local).all(axis=1)
    if bad.any():
        raise ErosionInputError(
            f"Mesh '{obj.name}' has a non-finite coordinate (NaN or infinity) at vertex {int(np.argmax(bad))}")
    m = _matrix(obj)
    world = _to_world(local, m)
    if not np.isfinite(world).all():
        raise ErosionInputError(f"Mesh '{obj.name}' has non-finite world coordinates (check its transform)")
    if np.ptp(world[:, 0]) <= 0.0 or np.ptp(world[:, 1]) <= 0.0:
        raise ErosionInputError(
            f"Mesh '{obj.name}' has no extent in world X or Y: erosion needs a terrain seen from above")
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


def _island_placement(obj, atoll, nx, ny, origin, cell_size):
    """The exact origin and cell size of an Atoll island's grid (the engine's, in double
    precision) when the detected grid is that island's; else the detected ones."""
    text = obj.get(ISLAND_SCENE_PROPERTY)
    native = getattr(atoll, "_atoll", None)
    if text is None or native is None or not hasattr(native, "island_grid"):
        return origin, cell_size
    try:
        gx, gy, g_origin, g_cell = native.island_grid(str(text))
    except Exception:  # a stored scene this engine no longer reads: keep the detected grid
        return origin, cell_size
    if (int(gx), int(gy)) != (nx, ny):
        return origin, cell_size
    g_origin = tuple(float(v) for v in g_origin)
    g_cell = tuple(float(v) for v in g_cell)
    if (max(abs(a - b) for a, b in zip(g_origin, origin)) > 1e-3 * min(cell_size)
            or max(abs(a - b) for a, b in zip(g_cell, cell_size)) > 1e-6 * min(cell_size)):
        return origin, cell_size
    return g_origin, g_cell


def sample_grid(world_bounds, resolution):
    """``(nx, ny, origin, cell)`` of a square-celled grid over XY bounds, *resolution*
    samples along the longer side."""
    (x0, y0), (x1, y1) = world_bounds
    resolution = int(resolution)
    if resolution < 2 or resolution > MAX_SAMPLES:
        raise ErosionInputError(f"Resolution {resolution}: use 2 to {MAX_SAMPLES} samples (0: automatic)")
    cell = max(x1 - x0, y1 - y0) / (resolution - 1)
    nx = max(2, int(round((x1 - x0) / cell)) + 1)
    ny = max(2, int(round((y1 - y0) / cell)) + 1)
    return nx, ny, (float(x0), float(y0)), (float(cell), float(cell))


def raycast_heights(context, obj, resolution):
    """Sample the (evaluated) mesh from above on a regular grid over its XY bounds.

    Samples where no ray hits the surface (holes, outside a non-rectangular outline) take
    the lowest height of the mesh.
    """
    from mathutils import Matrix, Vector
    from mathutils.bvhtree import BVHTree

    depsgraph = context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        local = mesh_positions(mesh)
        n_faces = len(mesh.polygons)
    finally:
        evaluated.to_mesh_clear()
    if len(local) == 0 or n_faces == 0:
        raise ErosionInputError(f"Mesh '{obj.name}' has no faces after its modifiers")
    if not np.isfinite(local).all():
        raise ErosionInputError(f"Mesh '{obj.name}' has non-finite coordinates after its modifiers")
    m = _matrix(obj)
    world = _to_world(local, m)
    lo, hi = world.min(axis=0), world.max(axis=0)
    nx, ny, origin, cell = sample_grid(((lo[0], lo[1]), (hi[0], hi[1])), resolution)
    bvh = BVHTree.FromObject(obj, depsgraph)
    matrix = Matrix(m.tolist())
    inverse = matrix.inverted()
    direction = (inverse.to_3x3() @ Vector((0.0, 0.0, -1.0))).normalized()
    top = float(hi[2]) + max(1.0, 0.01 * float(hi[2] - lo[2]))
    heights = np.full((ny, nx), np.nan, dtype=np.float64)
    ray_cast = bvh.ray_cast
    for j in range(ny):
        y = origin[1] + cell[1] * j
        row = heights[j]
        for i in range(nx):
            start = inverse @ Vector((origin[0] + cell[0] * i, y, top))
            location = ray_cast(start, direction)[0]
            if location is not None:
                row[i] = (matrix @ location).z
    hit = np.isfinite(heights)
    if not hit.any():
        raise ErosionInputError(f"Mesh '{obj.name}': no ray from above hit its surface")
    heights[~hit] = float(lo[2])
    return TerrainGrid(heights.astype(np.float32), origin, cell, 'SAMPLED')


def read_terrain(context, obj, resolution=0, atoll=None):
    """The height field of *obj* (world XY, metres). *resolution* 0: an Atoll island's (or any
    regular grid mesh's) own grid, other meshes sampled with DEFAULT_SAMPLES along their
    longer side; > 0: always ray-cast at that resolution. Raises ErosionInputError."""
    world = check_mesh(obj)
    resolution = int(resolution)
    if resolution == 0:
        has_modifiers = any(mod.show_viewport for mod in obj.modifiers)
        grid = None if has_modifiers else regular_grid(world)
        if grid is not None:
            nx, ny, origin, cell_size, heights = grid
            if atoll is not None:
                origin, cell_size = _island_placement(obj, atoll, nx, ny, origin, cell_size)
            return TerrainGrid(np.ascontiguousarray(heights, dtype=np.float32), origin, cell_size, 'GRID')
        resolution = DEFAULT_SAMPLES
    return raycast_heights(context, obj, resolution)


def read_mesh_surface(obj):
    """World vertices (n, 3) and triangles (m, 3) of *obj*'s own mesh (modifiers are not
    applied): the terrain of the "mesh" representation, eroded in place. Raises ErosionInputError."""
    world = check_mesh(obj)
    mesh = obj.data
    mesh.calc_loop_triangles()
    triangles = np.zeros(len(mesh.loop_triangles) * 3, dtype=np.int64)
    if len(triangles):
        mesh.loop_triangles.foreach_get("vertices", triangles)
    triangles = triangles.reshape(-1, 3)
    if np.linalg.det(_matrix(obj)[:3, :3]) < 0.0:  # a mirroring transform turns the faces inside out
        triangles = triangles[:, ::-1].copy()
    return world, triangles


def mesh_placeholder_grid(world):
    """The TerrainGrid of a "mesh" run: no samples, the mesh's XY box and its mean spacing."""
    lo = world.min(axis=0)
    spacing = max(float(np.ptp(world[:, 0]) + np.ptp(world[:, 1])) / (2.0 * max(np.sqrt(len(world)), 1.0)), 1e-6)
    return TerrainGrid(np.zeros((1, 1), dtype=np.float32), (float(lo[0]), float(lo[1])), (spacing, spacing), 'MESH')


def water_level_of(obj):
    """The water level an object carries: an Atoll island's (its stored scene), or the one an
    eroded object inherited; None if it has none."""
    text = obj.get(ISLAND_SCENE_PROPERTY) if obj is not None else None
    if text is not None:
        try:
            return float(json.loads(str(text))["island"]["water_level"])
        except (ValueError, KeyError, TypeError):
            pass
    value = obj.get(WATER_LEVEL_PROPERTY) if obj is not None else None
    return float(value) if isinstance(value, (int, float)) else None


# --------------------------------------------------------------------------------------
# Flow
# --------------------------------------------------------------------------------------

def _strokes_flow(strokes, width, speed, vertical_width):
    return {"kind": "strokes", "vertical_width": float(vertical_width),
            "strokes": [{"points": np.asarray(points, dtype=np.float64).tolist(), "width": float(width),
                         "speed": float(speed)} for points in strokes]}


def flow_overrides(context, values):
    """``(flow dict or None, note)`` for the chosen flow source. The note says what was read."""
    source = values.get("flow_source", 'PRESET')
    if source == 'PRESET':
        return None, ""
    if source == 'NONE':
        return {"air": {"kind": "none"}, "water": {"kind": "none"}}, "still air and water"
    if source == 'VDB':
        path = bpy.path.abspath(values.get("vdb_path", ""))
        if not values.get("vdb_path"):
            raise ErosionInputError("Flow from a VDB file: choose the file (VDB Flow File)")
        if not os.path.isfile(path):
            raise ErosionInputError(f"Flow from a VDB file: '{path}' does not exist")
        grid = values.get("vdb_grid") or "vel"
        medium = "air" if values.get("vdb_medium", 'WATER') == 'AIR' else "water"
        return {medium: {"kind": "vdb", "path": path, "grid": grid}}, f"{medium} from {os.path.basename(path)}:{grid}"
    if source == 'SKETCH':
        width = float(values.get("flow_width", 100.0))
        speed = float(values.get("flow_speed", 5.0))
        vertical = float(values.get("flow_vertical_width", 0.0))
        if not (width > 0.0):
            raise ErosionInputError(f"Flow width is {width} m: it must be positive")
        obj = sketch.find_flow_sketch(context)
        if obj is None:
            raise ErosionInputError(
                "Flow from the sketch: there is no Atoll Sketch with 'wind' or 'currents' layers")
        frame = context.scene.frame_current
        flow, notes = {}, []
        for layer, medium in ((sketch.WIND_LAYER, "air"), (sketch.CURRENTS_LAYER, "water")):
            try:
                strokes = sketch.read_flow_strokes(obj, layer, frame)
            except sketch.SketchError as err:
                raise ErosionInputError(f"Sketch '{obj.name}': {err}") from err
            if strokes:
                flow[medium] = _strokes_flow(strokes, width, speed, vertical)
                notes.append(f"{medium}: {len(strokes)} '{layer}' stroke{'s' if len(strokes) != 1 else ''}")
        if not flow:
            raise ErosionInputError(
                f"Flow from the sketch: the layers 'wind' and 'currents' of '{obj.name}' have no strokes")
        return flow, ", ".join(notes)
    raise ErosionInputError(f"Unknown flow source '{source}'")


def explain_flow_error(message):
    """``erosion.flow.air.strokes[2].points: ...`` -> mention the sketch layer that drew it."""
    match = re.match(r"^erosion\.flow\.(air|water)\.strokes\[(\d+)\]", message)
    if match:
        layer = sketch.WIND_LAYER if match.group(1) == "air" else sketch.CURRENTS_LAYER
        return f"Layer '{layer}', stroke {match.group(2)} ({message})"
    return message


# --------------------------------------------------------------------------------------
# The plan
# --------------------------------------------------------------------------------------

@dataclass
class ErosionPlan:
    """What one Erode will do, computed without touching bpy.data."""

    inputs: ErosionInputs
    source_name: str
    mode: str                 # 'REPLACE' or 'NEW'
    grid: TerrainGrid
    representation: str       # what the resolved preset says
    water_level: float
    show_trajectories: bool = False
    flow_note: str = ""
    resolved: dict = field(default_factory=dict)


def output_folder(context, preferred):
    """Folder for the files of a volumetric result: the export folder of the preferences;
    for a '//' folder while the .blend is unsaved, the system's temporary folder."""
    preferred = preferred or "//atoll_export"
    if preferred.startswith("//") and not bpy.data.filepath:
        return os.path.join(tempfile.gettempdir(), "atoll_erosion")
    return os.path.join(bpy.path.abspath(preferred), "erosion")


def _file_stem(folder, name):
    """A file stem no Volume data-block uses yet (Blender caches VDB grids by file path, so a
    new volume must not read a file that an existing one has loaded)."""
    base = bpy.path.clean_name(name) + "_eroded"
    used = {os.path.normpath(bpy.path.abspath(v.filepath)) for v in bpy.data.volumes}
    stem, n = base, 1
    while os.path.normpath(os.path.join(folder, stem + ".vdb")) in used:
        n += 1
        stem = f"{base}_{n}"
    return stem


def parse_overrides(text):
    """The Advanced JSON overrides of the erosion section: a dict (or {} for empty text)."""
    text = (text or "").strip()
    if not text:
        return {}
    try:
        value = json.loads(text)
    except ValueError as err:
        raise ErosionInputError(f"Advanced overrides: not valid JSON ({err})") from None
    if not isinstance(value, dict):
        raise ErosionInputError("Advanced overrides: must be a JSON object, e.g. {\"max_steps\": 500}")
    return value


def plan_erosion(context, obj, values, atoll, export_folder="//atoll_export"):
    """Read *obj*, the flow and *values* into an ErosionPlan. Raises ErosionInputError;
    bpy.data is not changed."""
    check_counts(int(values["particles"]), int(values["iterations"]))
    preset_name = values["preset"]
    if preset_name not in atoll.EROSION_PRESETS:
        raise ErosionInputError(f"Unknown erosion preset '{preset_name}' (one of {', '.join(atoll.EROSION_PRESETS)})")
    preset = atoll.erosion_preset(preset_name)
    if values.get("use_island_water_level", True):
        level = water_level_of(obj)
        water_level = 0.0 if level is None else level
    else:
        water_level = float(values["water_level"])
    if not np.isfinite(water_level):
        raise ErosionInputError(f"Water level {water_level}: must be a finite height (m)")
    flow, note = flow_overrides(context, values)
    overrides = parse_overrides(values.get("overrides", ""))
    scene = erosion_scene(values, preset, water_level, flow=flow, overrides=overrides)
    mesh_vertices = mesh_faces = None
    if values.get("terrain") == 'MESH':
        mesh_vertices, mesh_faces = read_mesh_surface(obj)
        grid = mesh_placeholder_grid(mesh_vertices)
    else:
        grid = read_terrain(context, obj, values.get("resolution", 0), atoll)
    if hasattr(atoll, "resolve_erosion"):  # the engine's own validation of the parameters
        try:
            resolved = atoll.resolve_erosion(scene)
        except ValueError as err:
            raise ErosionInputError(explain_flow_error(str(err))) from err
    else:
        resolved = preset
    representation = (resolved.get("terrain") or {}).get("representation", "height_field")
    folder = output_folder(context, export_folder)
    if mesh_vertices is not None:
        inputs = ErosionInputs(scene=scene, output=(folder, _file_stem(folder, obj.name)),
                               mesh_vertices=mesh_vertices, mesh_faces=mesh_faces)
    else:
        inputs = ErosionInputs(scene=scene, height=grid.height, origin=tuple(grid.origin),
                               cell_size=tuple(grid.cell_size), output=(folder, _file_stem(folder, obj.name)))
    return ErosionPlan(inputs=inputs, source_name=obj.name, mode=values.get("result_mode", 'REPLACE'),
                       grid=grid, representation=representation, water_level=water_level,
                       show_trajectories=bool(values.get("show_trajectories")), flow_note=note, resolved=resolved)


# --------------------------------------------------------------------------------------
# Writing results
# --------------------------------------------------------------------------------------

def grid_mesh_arrays(height, origin, cell_size):
    """World vertices (nx*ny, 3) and quads of a height grid; vertex k = j * nx + i."""
    ny, nx = height.shape
    xs = origin[0] + cell_size[0] * np.arange(nx)
    ys = origin[1] + cell_size[1] * np.arange(ny)
    gx, gy = np.meshgrid(xs, ys)
    vertices = np.column_stack([gx.ravel(), gy.ravel(), np.asarray(height, dtype=np.float64).ravel()])
    k = np.arange(nx * ny, dtype=np.int32).reshape(ny, nx)
    quads = np.stack([k[:-1, :-1], k[:-1, 1:], k[1:, 1:], k[1:, :-1]], axis=-1).reshape(-1, 4)
    return vertices, quads


def new_mesh(name, local_vertices, faces):
    """A mesh from (n, 3) positions and (m, k) faces (all with k corners)."""
    faces = np.asarray(faces, dtype=np.int32)
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(local_vertices))
    mesh.vertices.foreach_set("co", np.asarray(local_vertices, dtype=np.float32).ravel())
    if len(faces):
        corners = faces.shape[1]
        mesh.loops.add(faces.size)
        mesh.loops.foreach_set("vertex_index", faces.ravel())
        mesh.polygons.add(len(faces))
        mesh.polygons.foreach_set("loop_start", np.arange(0, faces.size, corners, dtype=np.int32))
    mesh.update(calc_edges=True)
    return mesh


def set_point_attribute(mesh, name, values, kind='FLOAT'):
    """Create or overwrite a POINT attribute."""
    attribute = mesh.attributes.get(name)
    if attribute is not None and (attribute.data_type != kind or attribute.domain != 'POINT'):
        mesh.attributes.remove(attribute)
        attribute = None
    if attribute is None:
        attribute = mesh.attributes.new(name, kind, 'POINT')
    dtype = np.int32 if kind == 'INT' else np.float32
    attribute.data.foreach_set("value", np.ascontiguousarray(values, dtype=dtype).ravel())
    return attribute


def _point_attributes(mesh):
    """Scalar POINT attributes a new mesh can inherit by nearest grid sample: name -> (kind, values)."""
    out = {}
    for attribute in mesh.attributes:
        if (attribute.domain != 'POINT' or attribute.name.startswith(".") or attribute.name == "position"
                or attribute.name in EROSION_ATTRIBUTES or attribute.data_type not in ('FLOAT', 'INT')):
            continue
        values = np.zeros(len(attribute.data), dtype=np.int32 if attribute.data_type == 'INT' else np.float32)
        attribute.data.foreach_get("value", values)
        out[attribute.name] = (attribute.data_type, values)
    return out


def _nearest_sample(grid, world_xy):
    """Index j * nx + i of the grid sample nearest each (x, y)."""
    ny, nx = grid.shape
    i = np.clip(np.rint((world_xy[:, 0] - grid.origin[0]) / grid.cell_size[0]), 0, nx - 1).astype(np.int64)
    j = np.clip(np.rint((world_xy[:, 1] - grid.origin[1]) / grid.cell_size[1]), 0, ny - 1).astype(np.int64)
    return j * nx + i


def _voxel_values(grid3, origin, voxel, points):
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


@dataclass
class PreparedResult:
    """A finished run converted for bpy (world coordinates), checked, nothing written yet."""

    height_based: bool
    world_vertices: np.ndarray
    faces: np.ndarray
    attributes: dict          # name -> (kind, flat values per vertex)
    same_topology: bool       # the eroded grid is the source mesh's own grid (keep its data)
    vdb_path: str = None
    trajectories: list = field(default_factory=list)
    report: dict = field(default_factory=dict)
    representation: str = ""


def prepare_result(plan, outcome, source_mesh=None):
    """Check the engine's arrays and convert them (no bpy.data writes). Raises ValueError."""
    result = outcome.result
    report = dict(result.report)
    trajectories = [np.asarray(t, dtype=np.float64) for t in (getattr(result, "trajectories", None) or [])
                    if len(t) >= 2] if plan.show_trajectories else []
    inherited = _point_attributes(source_mesh) if (source_mesh is not None and plan.grid.kind == 'GRID') else {}
    if getattr(result, "vertex_erosion", None) is not None:  # the mesh itself, moved
        vertices = np.asarray(result.mesh_vertices, dtype=np.float64).reshape(-1, 3)
        if not np.isfinite(vertices).all():
            raise ValueError("erosion result: non-finite mesh vertices")
        if source_mesh is not None and len(source_mesh.vertices) != len(vertices):
            raise ValueError("erosion result: the mesh's vertex count changed while the erosion ran")
        attributes = {name: ('FLOAT', np.asarray(getattr(result, "vertex_" + name), dtype=np.float32))
                      for name in EROSION_ATTRIBUTES}
        return PreparedResult(False, vertices, np.asarray(result.mesh_faces), attributes, True,
                              trajectories=trajectories, report=report, representation=result.representation)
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
            attributes[name] = ('FLOAT', values.ravel())
        world, quads = grid_mesh_arrays(height, tuple(result.origin), tuple(result.cell_size))
        same = (plan.grid.kind == 'GRID' and plan.grid.shape == (ny, nx) and source_mesh is not None
                and len(source_mesh.vertices) == nx * ny)
        if same:
            if "height" in inherited:
                attributes["height"] = ('FLOAT', height.ravel())
        elif inherited:
            nearest = _nearest_sample(plan.grid, world[:, :2])
            for name, (kind, values) in inherited.items():
                if len(values) == plan.grid.height.size:
                    attributes.setdefault(name, (kind, values[nearest]))
            if "height" in inherited:
                attributes["height"] = ('FLOAT', height.ravel())
        return PreparedResult(True, world, quads, attributes, same, trajectories=trajectories, report=report,
                              representation=result.representation)
    vertices = np.asarray(result.mesh_vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(result.mesh_faces, dtype=np.int32).reshape(-1, 3)
    if not np.isfinite(vertices).all():
        raise ValueError("erosion result: non-finite mesh vertices")
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise ValueError("erosion result: mesh face index out of range")
    vdb = outcome.paths.get("vdb")
    if not vdb or not os.path.isfile(vdb):
        raise ValueError("erosion result: the engine wrote no VDB file for the volume")
    attributes = {}
    voxel = float(result.voxel_size)
    for name, grid3 in (("erosion", result.voxel_erosion), ("deposition", result.voxel_deposition)):
        if grid3 is not None and len(vertices):
            # a fraction of a voxel, as metres of the voxel's height
            attributes[name] = ('FLOAT', _voxel_values(np.asarray(grid3, dtype=np.float32), result.voxel_origin,
                                                       voxel, vertices) * voxel)
        else:
            attributes[name] = ('FLOAT', np.zeros(len(vertices), dtype=np.float32))
    if inherited and len(vertices):
        nearest = _nearest_sample(plan.grid, vertices[:, :2])
        for name, (kind, values) in inherited.items():
            if len(values) == plan.grid.height.size:
                attributes[name] = (kind, values[nearest])
        if "height" in inherited:
            attributes["height"] = ('FLOAT', vertices[:, 2].astype(np.float32))
    return PreparedResult(False, vertices, faces, attributes, False, vdb_path=vdb, trajectories=trajectories,
                          report=report, representation=result.representation)


def _volume_material():
    material = bpy.data.materials.get(VOLUME_MATERIAL_NAME)
    if material is not None:
        return material
    material = bpy.data.materials.new(VOLUME_MATERIAL_NAME)
    if material.node_tree is None:
        material.use_nodes = True  # Blender 4.x; 5.0 materials always have a node tree
    tree = material.node_tree
    tree.nodes.clear()
    volume = tree.nodes.new("ShaderNodeVolumePrincipled")
    volume.location = (0, 0)
    if hasattr(volume, "density_attribute"):
        volume.density_attribute = "density"
    for name, value in (("Color", (0.55, 0.45, 0.33, 1.0)), ("Density", 8.0)):
        socket = volume.inputs.get(name)
        if socket is not None:
            socket.default_value = value
    density_input = volume.inputs.get("Density Attribute")
    if density_input is not None and hasattr(density_input, "default_value"):
        density_input.default_value = "density"
    output = tree.nodes.new("ShaderNodeOutputMaterial")
    output.location = (300, 0)
    tree.links.new(volume.outputs["Volume"], output.inputs["Volume"])
    return material


def _trajectory_curve(name, trajectories, bevel):
    curve = bpy.data.curves.new(name, 'CURVE')
    curve.dimensions = '3D'
    curve.bevel_depth = bevel
    for points in trajectories:
        spline = curve.splines.new('POLY')
        spline.points.add(len(points) - 1)
        co = np.column_stack([points, np.ones(len(points))]).astype(np.float32)
        spline.points.foreach_set("co", co.ravel())
    return curve


def _collection_of(obj, scene):
    return obj.users_collection[0] if obj.users_collection else scene.collection


def _put(scene, collection, name, data, kind, source_name):
    """Object *name* (reused if it is one this add-on made from *source_name* with the same
    type, else new) with *data*; the old data is removed if nothing else uses it."""
    obj = bpy.data.objects.get(name)
    if obj is not None and (obj.type != kind or obj.get(SOURCE_PROPERTY) != source_name):
        obj = None
    if obj is None:
        obj = bpy.data.objects.new(name, data)
        collection.objects.link(obj)
    else:
        _swap_data(obj, data)
        if scene.objects.get(obj.name) is None:
            collection.objects.link(obj)
    obj[SOURCE_PROPERTY] = source_name
    return obj


def _swap_data(obj, data):
    old = obj.data
    name = old.name if old is not None else data.name
    obj.data = data
    if old is not None and old.users == 0:
        _remove_made(old)
    data.name = name


def apply_erosion(context, plan, prepared):
    """Write *prepared* into bpy.data. Returns ``{"mesh": obj, "volume": obj or None,
    "trajectories": obj or None}``. On failure removes what it made and re-raises."""
    from mathutils import Matrix

    scene = context.scene
    source = bpy.data.objects.get(plan.source_name)
    if source is None or source.type != 'MESH':
        raise ValueError(f"'{plan.source_name}' is gone: it was deleted while the erosion ran")
    m = _matrix(source)
    made = []
    try:
        # ---- new data-blocks, nothing switched yet ----
        if prepared.same_topology:
            if len(source.data.vertices) != len(prepared.world_vertices):
                raise ValueError(f"'{source.name}' changed while the erosion ran")
            mesh = source.data.copy()
            made.append(mesh)
            mesh.vertices.foreach_set("co", _to_local(prepared.world_vertices, m).astype(np.float32).ravel())
            mesh.update()
        else:
            mesh = new_mesh(source.data.name, _to_local(prepared.world_vertices, m), prepared.faces)
            made.append(mesh)
            for material in source.data.materials:
                mesh.materials.append(material)
            if len(mesh.polygons):
                mesh.shade_smooth()
        for name, (kind, values) in prepared.attributes.items():
            set_point_attribute(mesh, name, values, kind)
        volume = None
        if prepared.vdb_path:
            volume = bpy.data.volumes.new(plan.source_name + _SUFFIX["VOLUME"])
            made.append(volume)
            volume.filepath = prepared.vdb_path
            if not volume.grids.load():
                raise ValueError(f"Blender cannot read '{prepared.vdb_path}': {volume.grids.error_message}")
            names = [g.name for g in volume.grids]
            if "density" not in names:
                raise ValueError(f"'{prepared.vdb_path}' has no 'density' grid (grids: {', '.join(names)})")
            had_material = bpy.data.materials.get(VOLUME_MATERIAL_NAME) is not None
            material = _volume_material()
            if not had_material:
                made.append(material)
            volume.materials.append(material)
        curve = None
        if prepared.trajectories:
            bevel = 0.1 * float(min(plan.grid.cell_size))
            curve = _trajectory_curve(plan.source_name + _SUFFIX["TRAJECTORIES"], prepared.trajectories, bevel)
            made.append(curve)
    except Exception:
        for block in reversed(made):
            _remove_made(block)
        raise

    # ---- switch over ----
    collection = _collection_of(source, scene)
    scene_json = json.dumps(plan.inputs.scene)
    report_json = json.dumps(prepared.report, default=float)
    if plan.mode == 'NEW':
        target = _put(scene, collection, plan.source_name + _SUFFIX["NEW"], mesh, 'MESH', plan.source_name)
        mesh.name = target.name
        target.matrix_world = source.matrix_world.copy()
        for other in context.selected_objects:
            other.select_set(False)
        context.view_layer.objects.active = target
        target.select_set(True)
    else:
        target = source
        _swap_data(source, mesh)
    target[EROSION_PROPERTY] = scene_json
    target[REPORT_PROPERTY] = report_json
    target[WATER_LEVEL_PROPERTY] = float(plan.water_level)
    created = {"mesh": target, "volume": None, "trajectories": None}
    if volume is not None:
        volume_object = _put(scene, collection, plan.source_name + _SUFFIX["VOLUME"], volume, 'VOLUME',
                             plan.source_name)
        volume_object.matrix_world = Matrix.Identity(4)  # the VDB is in world coordinates
        volume_object[EROSION_PROPERTY] = scene_json
        created["volume"] = volume_object
    if curve is not None:
        curve_object = _put(scene, collection, plan.source_name + _SUFFIX["TRAJECTORIES"], curve, 'CURVE',
                            plan.source_name)
        curve_object.matrix_world = Matrix.Identity(4)
        created["trajectories"] = curve_object
    return created


def _remove_made(block):
    if isinstance(block, bpy.types.Mesh):
        bpy.data.meshes.remove(block)
    elif isinstance(block, bpy.types.Volume):
        bpy.data.volumes.remove(block)
    elif isinstance(block, bpy.types.Curve):
        bpy.data.curves.remove(block)
    elif isinstance(block, bpy.types.Material):
        bpy.data.materials.remove(block)
