"""Erosion on the Blender side: bpy data -> the engine's erosion inputs, and results -> bpy data.

Two halves, so that the Erode operator can fail or be cancelled without touching the file:

* ``plan_erosion()`` reads the active mesh (its vertices; its evaluated triangles when it is
  sampled from above), the flow strokes and the parameters, and hands them to the engine,
  which checks them and builds the run's spec (``atoll.erosion_spec``, ``atoll.mesh_grid``):
  an ``ErosionPlan`` holding plain ``ErosionInputs``. Nothing changes.
* ``apply_erosion()`` writes a finished run (``atoll.erosion_mesh.eroded_surface``) into
  bpy.data: for height-based representations the eroded mesh (the input's data replaced, or
  a new object "<name> Eroded") with POINT attributes ``erosion`` and ``deposition`` [m]; for
  the "mesh" representation (Terrain: Mesh Surface) the same mesh with its vertices moved,
  its faces, UVs and materials kept, and the same attributes (and ``net_change``, deposition -
  erosion [m]); for volumetric ones the iso-surface mesh (with the terrain's materials) and a
  Volume object "<name> Volume" (the engine's VDB, hidden from render: a Principled Volume
  material with the ``density`` thresholded at the surface); optionally the particle trajectories as a curve "<name>
  Trajectories". New data-blocks are made first and removed again if anything fails, so an
  error leaves the file as it was.

See docs/erosion-addon.md for the choices made here.
"""

import copy
import json
import os
import shutil
import tempfile
from dataclasses import dataclass, field

import bpy
import numpy as np

from . import engine, exaggeration, sketch
from .scene_build import attribute_type

ISLAND_SCENE_PROPERTY = "atoll_scene"  # the island's scene JSON (scene_build.SCENE_PROPERTY)
EROSION_PROPERTY = "atoll_erosion"  # the scene dict of the run that made an object (JSON)
REPORT_PROPERTY = "atoll_erosion_report"  # its mass balance (JSON)
WATER_LEVEL_PROPERTY = "atoll_water_level"  # water level carried over to eroded objects [m]
SOURCE_PROPERTY = "atoll_eroded_from"  # name of the object an eroded object came from
WARNINGS_PROPERTY = "atoll_erosion_warnings"  # the run's warnings (JSON list of sentences)
VOLUME_MATERIAL_NAME = "Atoll Eroded Volume"
_SUFFIX = {"NEW": " Eroded", "VOLUME": " Volume", "TRAJECTORIES": " Trajectories"}


class ErosionInputError(ValueError):
    """A problem with the inputs, found before the engine runs; the message says what to fix."""


# --------------------------------------------------------------------------------------
# Reading the terrain
# --------------------------------------------------------------------------------------


def mesh_positions(mesh):
    """Vertex positions of a mesh in its own space, (n, 3) float64."""
    flat = np.zeros(len(mesh.vertices) * 3, dtype=np.float32)
    if len(flat):
        mesh.vertices.foreach_get("co", flat)
    return flat.reshape(-1, 3).astype(np.float64)


def mesh_triangles(mesh):
    """Vertex indices of a mesh's triangulated faces, (m, 3) int64."""
    mesh.calc_loop_triangles()
    triangles = np.zeros(len(mesh.loop_triangles) * 3, dtype=np.int64)
    if len(triangles):
        mesh.loop_triangles.foreach_get("vertices", triangles)
    return triangles.reshape(-1, 3)


def check_mesh(obj):
    """Refuse meshes erosion cannot use; returns the world positions of the vertices."""
    if obj is None or obj.type != "MESH":
        raise ErosionInputError(f"'{getattr(obj, 'name', obj)}' is not a mesh: select an Atoll island or another mesh")
    return engine.load().mesh_grid.surface_positions(mesh_positions(obj.data), obj.matrix_world, len(obj.data.polygons), obj.name)


def evaluated_triangles(context, obj):
    """World vertices and triangles of *obj*'s evaluated mesh (its modifiers applied)."""
    evaluated = obj.evaluated_get(context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    try:
        local, triangles = exaggeration.true_heights(obj, mesh_positions(mesh)), mesh_triangles(mesh)
    finally:
        evaluated.to_mesh_clear()
    if len(local) == 0 or len(triangles) == 0:
        raise ErosionInputError(f"Mesh '{obj.name}' has no faces after its modifiers")
    if not np.isfinite(local).all():
        raise ErosionInputError(f"Mesh '{obj.name}' has non-finite coordinates after its modifiers")
    grids = engine.load().mesh_grid
    return grids.to_world(local, grids.checked_matrix(obj.matrix_world, obj.name)), triangles


def read_terrain(context, obj, resolution=0):
    """The height field of *obj* (an ``atoll.mesh_grid.HeightGrid``, world XY, metres).
    *resolution* 0: an Atoll island's (or any regular grid mesh's) own grid, other meshes
    sampled from above with DEFAULT_SAMPLES along their longer side; > 0: always sampled at
    that resolution. Raises ValueError naming the problem."""
    grids = engine.load().mesh_grid
    world = check_mesh(obj)
    resolution = int(resolution)
    if resolution == 0:
        if not exaggeration.other_modifiers(obj):
            grid = grids.grid_placement(world, obj.get(ISLAND_SCENE_PROPERTY))
            if grid is not None:
                return grid
        resolution = grids.DEFAULT_SAMPLES
    vertices, triangles = evaluated_triangles(context, obj)
    return grids.sample_mesh(vertices, triangles, resolution, obj.name)


def read_mesh_surface(obj):
    """World vertices (n, 3) and triangles (m, 3) of *obj*'s own mesh (modifiers are not
    applied): the terrain of the "mesh" representation, eroded in place. Raises ValueError."""
    world = check_mesh(obj)
    triangles = mesh_triangles(obj.data)
    if np.linalg.det(np.array(obj.matrix_world)[:3, :3]) < 0.0:  # a mirror turns the faces inside out
        triangles = triangles[:, ::-1].copy()
    return world, triangles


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


def flow_overrides(context, values):
    """``(flow dict or None, note)`` for the chosen flow source. The note says what was read."""
    spec = engine.load().erosion_spec
    source = values.get("flow_source", "PRESET")
    if source == "PRESET":
        return None, ""
    if source == "NONE":
        return spec.still_flow(), "still air and water"
    if source == "VDB":
        if not values.get("vdb_path"):
            raise ErosionInputError("Flow from a VDB file: choose the file (VDB Flow File)")
        path = bpy.path.abspath(values["vdb_path"])
        grid = values.get("vdb_grid") or "vel"
        medium = "air" if values.get("vdb_medium", "WATER") == "AIR" else "water"
        return spec.vdb_flow(path, grid, medium), f"{medium} from {os.path.basename(path)}:{grid}"
    if source == "SKETCH":
        obj = sketch.find_flow_sketch(context)
        if obj is None:
            raise ErosionInputError("Flow from the sketch: there is no Atoll Sketch with 'wind' or 'currents' layers")
        rules = sketch.layers()
        flow, notes = {}, []
        for layer, medium in ((rules.WIND_LAYER, "air"), (rules.CURRENTS_LAYER, "water")):
            try:
                strokes = sketch.read_flow_strokes(obj, layer, context.scene.frame_current)
            except ValueError as err:
                raise ErosionInputError(f"Sketch '{obj.name}': {err}") from err
            if strokes:
                flow[medium] = spec.strokes_flow(
                    strokes,
                    values.get("flow_width", 100.0),
                    values.get("flow_speed", 5.0),
                    values.get("flow_vertical_width", 0.0),
                )
                notes.append(f"{medium}: {len(strokes)} '{layer}' stroke{'s' if len(strokes) != 1 else ''}")
        if not flow:
            raise ErosionInputError(f"Flow from the sketch: the layers 'wind' and 'currents' of '{obj.name}' have no strokes")
        return flow, ", ".join(notes)
    raise ErosionInputError(f"Unknown flow source '{source}'")


# --------------------------------------------------------------------------------------
# The plan
# --------------------------------------------------------------------------------------


@dataclass
class ErosionPlan:
    """What one Erode will do, computed without touching bpy.data."""

    inputs: object  # atoll.erosion_spec.ErosionInputs
    source_name: str
    mode: str  # 'REPLACE' or 'NEW'
    grid: object  # atoll.mesh_grid.HeightGrid
    representation: str  # what the resolved preset says
    water_level: float
    show_trajectories: bool = False
    flow_note: str = ""
    resolved: dict = field(default_factory=dict)
    scale_note: str = ""  # how the preset was scaled to the terrain ('' when it was not)
    warnings: list = field(default_factory=list)  # found before the run (the particle radius)
    values: dict = field(default_factory=dict)  # the flat parameters it was planned with


def unsaved_folder():
    """Where volumetric results wait while the .blend is unsaved; saving moves them next to it
    (keep_volumes_with_the_file)."""
    return os.path.join(tempfile.gettempdir(), "atoll_erosion")


def output_folder(context, preferred):
    """Folder for the files of a volumetric result: the export folder of the preferences;
    for a '//' folder while the .blend is unsaved, unsaved_folder()."""
    preferred = preferred or "//atoll_export"
    if preferred.startswith("//") and not bpy.data.filepath:
        return unsaved_folder()
    return os.path.join(bpy.path.abspath(preferred), "erosion")


def _inside(path, folder):
    path, folder = os.path.normcase(os.path.abspath(path)), os.path.normcase(os.path.abspath(folder))
    return os.path.commonpath([path, folder]) == folder


def keep_volumes_with_the_file(filepath, export_folder="//atoll_export"):
    """Before a .blend is saved to *filepath*: each Volume whose VDB file still waits in
    unsaved_folder() gets a copy in the export folder next to the new .blend and a path relative
    to it ('//atoll_export/erosion/<name>.vdb'), so the file and its results travel together. A file
    that cannot be copied keeps its path (the save goes on)."""
    if not filepath:
        return
    waiting = unsaved_folder()
    preferred = export_folder or "//atoll_export"
    base = os.path.dirname(os.path.abspath(filepath))
    folder = os.path.join(base, preferred[2:] if preferred.startswith("//") else preferred, "erosion")
    for volume in bpy.data.volumes:
        source = bpy.path.abspath(volume.filepath)
        if not volume.filepath or not _inside(source, waiting) or not os.path.isfile(source):
            continue
        try:
            os.makedirs(folder, exist_ok=True)
            stem, n = os.path.splitext(os.path.basename(source))[0], 1
            target = os.path.join(folder, stem + ".vdb")
            while os.path.exists(target):
                n += 1
                target = os.path.join(folder, f"{stem}_{n}.vdb")
            shutil.copy2(source, target)
        except OSError:
            continue
        _LOADED_VDB_PATHS.add(os.path.normpath(target))
        relative = os.path.relpath(target, base)
        volume.filepath = "//" + relative.replace(os.sep, "/") if not os.path.isabs(relative) else target


# VDB files a Volume has loaded in this session: Blender keeps their grids cached by file path even
# after the Volume data-block is removed, so a later run must not write to one of them again.
_LOADED_VDB_PATHS = set()


def _file_stem(folder, name):
    """A file stem no Volume data-block uses yet, nor used earlier in this session (Blender caches
    VDB grids by file path, so a new volume must not read a file that a volume has loaded)."""
    base = bpy.path.clean_name(name) + "_eroded"
    used = {os.path.normpath(bpy.path.abspath(v.filepath)) for v in bpy.data.volumes} | _LOADED_VDB_PATHS
    stem, n = base, 1
    while os.path.normpath(os.path.join(folder, stem + ".vdb")) in used:
        n += 1
        stem = f"{base}_{n}"
    return stem


def _grid_bounds(grid):
    """World bounds ``(low, high)`` of a HeightGrid's samples [m]."""
    ny, nx = grid.shape
    low = (float(grid.origin[0]), float(grid.origin[1]), float(np.min(grid.height)))
    high = (
        low[0] + (nx - 1) * float(grid.cell_size[0]),
        low[1] + (ny - 1) * float(grid.cell_size[1]),
        float(np.max(grid.height)),
    )
    return low, high


def source_position(context, values):
    """World (x, y, z) [m] of the source the artist placed (the 3D cursor, or an object's origin),
    or None to keep the preset's. Raises ErosionInputError for a missing object."""
    place = values.get("source_at", "PRESET")
    if place == "CURSOR":
        return tuple(context.scene.cursor.location)
    if place == "OBJECT":
        name = values.get("source_object", "")
        obj = bpy.data.objects.get(name) if name else None
        if obj is None:
            raise ErosionInputError(
                f"Source Object '{name}' does not exist: pick the Empty (or any object) whose origin is the source"
                if name
                else "Source: Object needs a Source Object (an Empty, say, placed where the particles start)"
            )
        return tuple(obj.matrix_world.translation)
    return None


def _radius_of(resolved):
    particle = (resolved.get("erosion") or {}).get("particle") or {}
    return max(float(particle.get("radius", 1.0)), float(particle.get("radius_max", 0.0)))


def plan_erosion(context, obj, values, export_folder="//atoll_export"):
    """Read *obj*, the flow and *values* (the operator's flat parameters) into an ErosionPlan.
    With ``scale_to_terrain`` (default on) the preset's lengths and places are scaled to the
    terrain's bounds (``atoll.erosion_scale``). Raises ValueError naming the problem (a particle
    radius over half the terrain's smaller side among them); bpy.data is not changed."""
    atoll = engine.load()
    spec = atoll.erosion_spec
    scaling = atoll.erosion_scale
    spec.check_counts(int(values["particles"]), int(values["iterations"]))
    preset_name = values["preset"]
    if preset_name not in atoll.EROSION_PRESETS:
        raise ErosionInputError(f"Unknown erosion preset '{preset_name}' (one of {', '.join(atoll.EROSION_PRESETS)})")
    preset = atoll.erosion_preset(preset_name)
    on_mesh = values.get("terrain") == "MESH"
    if on_mesh:
        vertices, faces = read_mesh_surface(obj)
        grid = atoll.mesh_grid.mesh_placeholder_grid(vertices)
        low, high = scaling.terrain_bounds(vertices)
    else:
        grid = read_terrain(context, obj, values.get("resolution", 0))
        low, high = _grid_bounds(grid)
    scaled = scaling.scale_preset(preset, low, high, grid_terrain=not on_mesh) if values.get("scale_to_terrain", True) else None
    if values.get("use_island_water_level", True):
        level = water_level_of(obj)
        water_level = level if level is not None else (scaled.water_level if scaled is not None else 0.0)
    else:
        water_level = float(values["water_level"])
    if not np.isfinite(water_level):
        raise ErosionInputError(f"Water level {water_level}: must be a finite height (m)")
    flow, note = flow_overrides(context, values)
    overrides = spec.parse_overrides(values.get("overrides", ""))
    position = source_position(context, values)
    if position is not None:
        emitter = copy.deepcopy((scaled.section if scaled is not None else preset).get("emitter") or {})
        if emitter.get("kind") != "source":
            raise ErosionInputError(
                f"The preset '{preset_name}' releases its particles as {emitter.get('kind', 'nothing')}, from no single "
                "source: Source at the 3D cursor or an object needs a preset with a source "
                "(river, tunnel, karst, meanders, volcano)"
            )
        emitter["position"] = [float(c) for c in position]
        overrides = {**overrides, "emitter": {**emitter, **(overrides.get("emitter") or {})}}
    scene = spec.erosion_scene(
        values,
        preset,
        water_level,
        flow=flow,
        overrides=overrides,
        scaled=scaled.section if scaled is not None else None,
    )
    folder = output_folder(context, export_folder)
    output = (folder, _file_stem(folder, obj.name))
    if on_mesh:
        inputs = spec.ErosionInputs(scene=scene, output=output, mesh_vertices=vertices, mesh_faces=faces)
    else:
        inputs = spec.ErosionInputs(
            scene=scene, height=grid.height, origin=tuple(grid.origin), cell_size=tuple(grid.cell_size), output=output
        )
    try:
        resolved = atoll.resolve_erosion(scene)  # the engine's own validation of the parameters
    except ValueError as err:
        raise ErosionInputError(spec.explain_flow_error(err)) from err
    radius = _radius_of(resolved)
    warnings = scaling.radius_warnings(radius, low, high)  # raises above half the terrain
    if on_mesh:
        warnings += scaling.edge_warnings(radius, vertices, faces)
    representation = (resolved.get("terrain") or {}).get("representation", "height_field")
    return ErosionPlan(
        inputs=inputs,
        source_name=obj.name,
        mode=values.get("result_mode", "REPLACE"),
        grid=grid,
        representation=representation,
        water_level=water_level,
        show_trajectories=bool(values.get("show_trajectories")),
        flow_note=note,
        resolved=resolved,
        scale_note=scaled.describe() if scaled is not None else "",
        warnings=warnings,
        values=dict(values),
    )


# --------------------------------------------------------------------------------------
# Writing results
# --------------------------------------------------------------------------------------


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


def set_point_attribute(mesh, name, values, kind="FLOAT"):
    """Create or overwrite a POINT attribute."""
    attribute = mesh.attributes.get(name)
    if attribute is not None and (attribute.data_type != kind or attribute.domain != "POINT"):
        mesh.attributes.remove(attribute)
        attribute = None
    if attribute is None:
        attribute = mesh.attributes.new(name, kind, "POINT")
    dtype = np.int32 if kind == "INT" else np.float32
    attribute.data.foreach_set("value", np.ascontiguousarray(values, dtype=dtype).ravel())
    return attribute


def _point_attributes(mesh):
    """Scalar POINT attributes a new mesh can inherit by nearest grid sample: name -> values."""
    out = {}
    erosion_attributes = engine.get().erosion_mesh.RESULT_ATTRIBUTES
    for attribute in mesh.attributes:
        if (
            attribute.domain != "POINT"
            or attribute.name.startswith(".")
            or attribute.name == "position"
            or attribute.name in erosion_attributes
            or attribute.data_type not in ("FLOAT", "INT")
        ):
            continue
        values = np.zeros(len(attribute.data), dtype=np.int32 if attribute.data_type == "INT" else np.float32)
        attribute.data.foreach_get("value", values)
        out[attribute.name] = values
    return out


def prepare_result(plan, outcome, source_mesh=None):
    """The finished run as one mesh with attributes (``atoll.erosion_mesh.eroded_surface``), the
    source mesh's attributes carried over, and the warnings of the plan and of the run; no bpy.data
    writes. Raises ValueError (``atoll.erosion_mesh.InsideOutError`` for a mesh the run would turn
    inside out)."""
    atoll = engine.get()
    inherited = _point_attributes(source_mesh) if (source_mesh is not None and plan.grid.kind == "GRID") else {}
    prepared = atoll.erosion_mesh.eroded_surface(
        outcome.result,
        plan.grid,
        outcome.paths,
        inherited,
        len(source_mesh.vertices) if source_mesh is not None else None,
        plan.show_trajectories,
        source_vertices=plan.inputs.mesh_vertices,
    )
    prepared.warnings = list(plan.warnings) + atoll.erosion_scale.run_warnings(prepared.report)
    return prepared


#: The density of the engine's VDB is 0 (empty) ... 1 (full), its surface 0.5; the volume material
#: turns it into a solid with a thin soft shell: density THRESHOLD_LOW ... THRESHOLD_HIGH maps to
#: 0 ... VOLUME_DENSITY [1/m].
THRESHOLD_LOW, THRESHOLD_HIGH, VOLUME_DENSITY = 0.45, 0.55, 50.0


def _volume_material():
    """ "Atoll Eroded Volume": a Principled Volume whose density is the VDB's ``density`` grid
    thresholded at the terrain's surface (0.5) with a thin shell, sand-coloured. The Volume object is
    hidden from render by default (the surface mesh, with the terrain's material, is what renders);
    this is what shows when an artist turns it on."""
    material = bpy.data.materials.get(VOLUME_MATERIAL_NAME)
    if material is not None:
        return material
    material = bpy.data.materials.new(VOLUME_MATERIAL_NAME)
    if material.node_tree is None:
        material.use_nodes = True  # Blender 4.x; 5.0 materials always have a node tree
    tree = material.node_tree
    tree.nodes.clear()
    density = tree.nodes.new("ShaderNodeAttribute")
    density.attribute_type = "GEOMETRY"
    density.attribute_name = "density"
    density.location = (-600, 0)
    shell = tree.nodes.new("ShaderNodeMapRange")
    shell.location = (-350, 0)
    shell.clamp = True
    for name, value in (("From Min", THRESHOLD_LOW), ("From Max", THRESHOLD_HIGH), ("To Min", 0.0), ("To Max", VOLUME_DENSITY)):
        shell.inputs[name].default_value = value
    tree.links.new(density.outputs["Fac"], shell.inputs["Value"])
    volume = tree.nodes.new("ShaderNodeVolumePrincipled")
    volume.location = (0, 0)
    socket = volume.inputs.get("Color")
    if socket is not None:
        socket.default_value = (0.55, 0.45, 0.33, 1.0)
    density_input = volume.inputs.get("Density Attribute")
    if density_input is not None and hasattr(density_input, "default_value"):
        density_input.default_value = ""  # the density comes from the shell above, not multiplied again
    tree.links.new(shell.outputs["Result"], volume.inputs["Density"])
    output = tree.nodes.new("ShaderNodeOutputMaterial")
    output.location = (300, 0)
    tree.links.new(volume.outputs["Volume"], output.inputs["Volume"])
    return material


def _trajectory_curve(name, trajectories, bevel):
    curve = bpy.data.curves.new(name, "CURVE")
    curve.dimensions = "3D"
    curve.bevel_depth = bevel
    for points in trajectories:
        spline = curve.splines.new("POLY")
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
    if source is None or source.type != "MESH":
        raise ValueError(f"'{plan.source_name}' is gone: it was deleted while the erosion ran")
    grids = engine.get().mesh_grid
    m = grids.checked_matrix(source.matrix_world, source.name)
    made = []
    try:
        # ---- new data-blocks, nothing switched yet ----
        if prepared.same_topology:
            if len(source.data.vertices) != len(prepared.world_vertices):
                raise ValueError(f"'{source.name}' changed while the erosion ran")
            mesh = source.data.copy()
            made.append(mesh)
            mesh.vertices.foreach_set("co", grids.to_local(prepared.world_vertices, m).astype(np.float32).ravel())
            mesh.update()
        else:
            mesh = new_mesh(source.data.name, grids.to_local(prepared.world_vertices, m), prepared.faces)
            made.append(mesh)
            for material in source.data.materials:
                mesh.materials.append(material)
            if len(mesh.polygons):
                mesh.shade_smooth()
        for name, values in prepared.attributes.items():
            set_point_attribute(mesh, name, values, attribute_type(values))
        volume = None
        if prepared.vdb_path:
            volume = bpy.data.volumes.new(plan.source_name + _SUFFIX["VOLUME"])
            made.append(volume)
            # Relative to a saved .blend, as Blender's own paths are by default.
            volume.filepath = bpy.path.relpath(prepared.vdb_path) if bpy.data.filepath else prepared.vdb_path
            _LOADED_VDB_PATHS.add(os.path.normpath(bpy.path.abspath(prepared.vdb_path)))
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
    if plan.mode == "NEW":
        target = _put(scene, collection, plan.source_name + _SUFFIX["NEW"], mesh, "MESH", plan.source_name)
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
    target[WARNINGS_PROPERTY] = json.dumps(list(prepared.warnings))
    target[WATER_LEVEL_PROPERTY] = float(plan.water_level)
    created = {"mesh": target, "volume": None, "trajectories": None}
    if volume is not None:
        volume_object = _put(scene, collection, plan.source_name + _SUFFIX["VOLUME"], volume, "VOLUME", plan.source_name)
        volume_object.matrix_world = Matrix.Identity(4)  # the VDB is in world coordinates
        if volume_object.get(EROSION_PROPERTY) is None:  # new: the surface mesh renders, the volume is data
            volume_object.hide_render = True
            volume_object.display_type = "BOUNDS"
        volume_object[EROSION_PROPERTY] = scene_json
        created["volume"] = volume_object
    if curve is not None:
        curve_object = _put(scene, collection, plan.source_name + _SUFFIX["TRAJECTORIES"], curve, "CURVE", plan.source_name)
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
