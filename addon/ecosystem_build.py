"""The ecosystem on the Blender side: the active mesh -> the run's inputs, and a finished run ->
bpy data (docs/ecosystem-addon.md).

Two halves, as for the erosion (erosion_build), so that Grow Ecosystem can fail or be cancelled
without touching the file:

* ``plan_ecosystem()`` reads the terrain (an Atoll island's own grid, or any mesh sampled from
  above, with erosion_build's readers), the water level and the parameters into an
  ``EcosystemPlan``: the scene's ``ecosystem`` section and the height grid. Nothing changes.
* ``prepare_result()`` turns the engine's result into plain arrays: per object type the
  skeletons' points on the terrain with their ids, ages and fitness, and the environment's
  fields at the terrain mesh's vertices (the grid's own samples when the mesh is that grid,
  else bilinear samples). ``apply_ecosystem()`` writes them: the collection "Atoll Ecosystem"
  with one object per type (point skeletons as the vertices of a mesh, curves as open poly
  splines, regions as closed ones), a material per type in its display colour, and the POINT
  attributes ``eco_<material>`` and ``eco_current`` on the terrain mesh. A previous run's
  objects and attributes are replaced; new data-blocks are made first and removed again if
  anything fails.

The engine runs between the two (ui.ops): nothing here runs it.
"""

import json
import os
from dataclasses import dataclass, field

import bpy
import numpy as np

from . import erosion_build

COLLECTION_NAME = "Atoll Ecosystem"
RUN_PROPERTY = "atoll_ecosystem"  # on the collection: the ecosystem section of the run (JSON)
SOURCE_PROPERTY = "atoll_ecosystem_terrain"  # on the collection: the name of the terrain object
TYPE_PROPERTY = "atoll_ecosystem_type"  # on each object: the object type it shows
SKELETON_PROPERTY = "atoll_ecosystem_skeleton"  # 'point', 'curve' or 'region'
IDS_PROPERTY = "atoll_ecosystem_ids"  # per vertex (points) or spline (curves, regions), in order
AGES_PROPERTY = "atoll_ecosystem_ages"  # [s]
FITNESS_PROPERTY = "atoll_ecosystem_fitness"
FORCED_PROPERTY = "atoll_ecosystem_forced"
ATTRIBUTE_PREFIX = "eco_"  # the terrain's fields: eco_<material> [amount/m²], eco_current [m/s]
CURRENT_ATTRIBUTE = "eco_current"
MATERIAL_PREFIX = "Atoll Eco "
OBJECT_PREFIX = "Eco "

# The section's limits (docs/scene-file.md, the ecosystem section), checked before a run.
MAX_ITERATIONS = 10000
MAX_SPAWNS = 1000


class EcosystemInputError(ValueError):
    """A problem with the inputs, found before the engine runs; the message names the field."""


# --------------------------------------------------------------------------------------
# The plan
# --------------------------------------------------------------------------------------


@dataclass
class EcosystemPlan:
    """What one Grow Ecosystem will do, computed without touching bpy.data."""

    scene: dict  # {"ecosystem": {...}}
    grid: object  # atoll.mesh_grid.HeightGrid of the terrain
    source_name: str
    water_level: float
    definitions_note: str = "built-in definitions"

    @property
    def height(self):
        return self.grid.height

    @property
    def origin(self):
        return tuple(self.grid.origin)

    @property
    def cell_size(self):
        return tuple(self.grid.cell_size)


def definitions_of(values):
    """``(definitions, note)`` for the section: "default", or the absolute path of the chosen
    definitions file. Raises EcosystemInputError naming the field."""
    if values.get("definitions_source", "BUILTIN") == "BUILTIN":
        return "default", "built-in definitions"
    given = values.get("definitions_path", "")
    if not given:
        raise EcosystemInputError("Definitions File: choose a definitions JSON file (or use the built-in definitions)")
    path = os.path.normpath(bpy.path.abspath(given))
    if not os.path.isfile(path):
        raise EcosystemInputError(f"Definitions File '{given}': there is no such file")
    return path, os.path.basename(path)


def _checked_count(values, name, label, largest):
    value = int(values[name])
    if not 0 <= value <= largest:
        raise EcosystemInputError(f"{label} is {value}: use 0 to {largest}")
    return value


def plan_ecosystem(context, obj, values):
    """Read *obj* (an Atoll island or any terrain mesh) and *values* (the operator's flat
    parameters) into an EcosystemPlan. Raises ValueError naming the problem; bpy.data is not
    changed."""
    iterations = _checked_count(values, "iterations", "Iterations", MAX_ITERATIONS)
    spawns = _checked_count(values, "spawns_per_type", "Spawns per Type", MAX_SPAWNS)
    iteration_time = float(values["iteration_time"])
    if not (np.isfinite(iteration_time) and iteration_time > 0.0):
        raise EcosystemInputError(f"Iteration Time {iteration_time}: must be a positive number of seconds")
    definitions, note = definitions_of(values)
    grid = erosion_build.read_terrain(context, obj, values.get("resolution", 0))
    if values.get("use_island_water_level", True):
        level = erosion_build.water_level_of(obj)
        water_level = level if level is not None else 0.0
    else:
        water_level = float(values["water_level"])
    if not np.isfinite(water_level):
        raise EcosystemInputError(f"Water Level {water_level}: must be a finite height (m)")
    section = {
        "definitions": definitions,
        "water_level": water_level,
        "iterations": iterations,
        "iteration_time": iteration_time,
        "spawns_per_type": spawns,
        "seed": int(values.get("seed", 0)),
    }
    return EcosystemPlan(
        scene={"ecosystem": section},
        grid=grid,
        source_name=obj.name,
        water_level=water_level,
        definitions_note=note,
    )


# --------------------------------------------------------------------------------------
# The result as plain arrays
# --------------------------------------------------------------------------------------


def bilinear(values, origin, cell_size, xy):
    """*values* ((ny, nx) or (ny, nx, k), sample [j, i] at origin + (i dx, j dy)) at the world
    points *xy* (n, 2), bilinearly; points outside the grid take its nearest edge."""
    values = np.asarray(values, dtype=np.float64)
    ny, nx = values.shape[:2]
    u = np.clip((np.asarray(xy[:, 0], dtype=np.float64) - origin[0]) / cell_size[0], 0.0, nx - 1)
    v = np.clip((np.asarray(xy[:, 1], dtype=np.float64) - origin[1]) / cell_size[1], 0.0, ny - 1)
    i0 = np.minimum(np.floor(u).astype(np.int64), max(nx - 2, 0))
    j0 = np.minimum(np.floor(v).astype(np.int64), max(ny - 2, 0))
    i1, j1 = np.minimum(i0 + 1, nx - 1), np.minimum(j0 + 1, ny - 1)
    fu, fv = u - i0, v - j0
    if values.ndim == 3:
        fu, fv = fu[:, None], fv[:, None]
    low = values[j0, i0] * (1.0 - fu) + values[j0, i1] * fu
    high = values[j1, i0] * (1.0 - fu) + values[j1, i1] * fu
    return low * (1.0 - fv) + high * fv


@dataclass
class TypeObjects:
    """The objects of one type, as one Blender object will show them."""

    name: str
    skeleton: str  # 'point', 'curve', 'region'
    colour: tuple
    points: list  # per object: world (n, 3) float64, on the terrain
    ids: list
    ages: list
    fitness: list
    forced: list


@dataclass
class PreparedEcosystem:
    """A finished run ready to write: the objects by type, the terrain's attributes."""

    types: list  # TypeObjects, in the order the types first appear
    attributes: dict = field(default_factory=dict)  # name -> (n,) or (n, 3) float32 per terrain vertex
    summary: str = ""


def _vertex_fields(result, grid, source_obj):
    """The materials and currents at the terrain mesh's vertices: ``{name: array}``."""
    mesh = source_obj.data
    n = len(mesh.vertices)
    ny, nx = result.height.shape
    fields = {f"{ATTRIBUTE_PREFIX}{name}": np.asarray(values) for name, values in result.materials.items()}
    currents = np.asarray(result.currents)
    if grid.kind == "GRID" and n == nx * ny:  # vertex k = j * nx + i is sample (i, j)
        out = {name: values.reshape(-1).astype(np.float32) for name, values in fields.items()}
        flat = currents.reshape(-1, 2)
    else:
        world = erosion_build.mesh_positions(mesh) @ np.array(source_obj.matrix_world)[:3, :3].T
        world += np.array(source_obj.matrix_world)[:3, 3]
        xy = world[:, :2]
        out = {name: bilinear(values, result.origin, result.cell_size, xy).astype(np.float32) for name, values in fields.items()}
        flat = bilinear(currents, result.origin, result.cell_size, xy)
    out[CURRENT_ATTRIBUTE] = np.column_stack([flat, np.zeros(len(flat))]).astype(np.float32)
    for name, values in out.items():
        if not np.isfinite(values).all():
            raise ValueError(f"the run's field '{name}' has non-finite values")
    return out


def prepare_result(plan, result, source_obj=None):
    """The engine's EcosystemResult as a PreparedEcosystem (no bpy.data writes). *source_obj*:
    the terrain object, for its attributes (None: none are written). Raises ValueError."""
    by_type = {}
    base = np.asarray(result.base_height)
    for item in result.objects:
        points = np.asarray(item["points"], dtype=np.float64).reshape(-1, 2)
        if len(points) == 0 or not np.isfinite(points).all():
            raise ValueError(f"object {item['id']} ({item['type']}) has no usable skeleton")
        z = bilinear(base, result.origin, result.cell_size, points)
        group = by_type.get(item["type"])
        if group is None:
            colour = tuple(float(c) for c in result.type_colors.get(item["type"], (0.8, 0.8, 0.8)))
            group = by_type[item["type"]] = TypeObjects(item["type"], item["skeleton"], colour, [], [], [], [], [])
        group.points.append(np.column_stack([points, z]))
        group.ids.append(int(item["id"]))
        group.ages.append(float(item["age"]))
        group.fitness.append(float(item["fitness"]))
        group.forced.append(bool(item["forced"]))
    attributes = _vertex_fields(result, plan.grid, source_obj) if source_obj is not None else {}
    counts = ", ".join(f"{len(g.ids)} {g.name}" for g in by_type.values()) or "no objects"
    summary = f"{len(result.reports)} iterations: {counts}"
    return PreparedEcosystem(types=list(by_type.values()), attributes=attributes, summary=summary)


# --------------------------------------------------------------------------------------
# Writing into bpy.data
# --------------------------------------------------------------------------------------


def _type_material(name, colour, made):
    """The material "Atoll Eco <type>" in the type's display colour (reused, its colour set)."""
    material = bpy.data.materials.get(MATERIAL_PREFIX + name)
    if material is None:
        material = bpy.data.materials.new(MATERIAL_PREFIX + name)
        made.append(material)
    rgba = (*colour[:3], 1.0)
    material.diffuse_color = rgba  # the viewport's solid colour
    if material.node_tree is None:
        material.use_nodes = True  # Blender 4.x; 5.0 materials always have a node tree
    shader = next((n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled"), None)
    if shader is not None:
        shader.inputs["Base Color"].default_value = rgba
    return material


def _points_mesh(group):
    """A mesh whose vertices are the type's points, with POINT attributes eco_id, eco_age and
    eco_fitness."""
    mesh = bpy.data.meshes.new(OBJECT_PREFIX + group.name)
    co = np.concatenate(group.points).astype(np.float32)
    mesh.vertices.add(len(co))
    mesh.vertices.foreach_set("co", co.ravel())
    mesh.update()
    erosion_build.set_point_attribute(mesh, "eco_id", np.array(group.ids), "INT")
    erosion_build.set_point_attribute(mesh, "eco_age", np.array(group.ages))
    erosion_build.set_point_attribute(mesh, "eco_fitness", np.array(group.fitness))
    return mesh


def _skeleton_curve(group, bevel):
    """A curve with one poly spline per object: open for curves, closed for regions."""
    curve = bpy.data.curves.new(OBJECT_PREFIX + group.name, "CURVE")
    curve.dimensions = "3D"
    curve.bevel_depth = bevel
    for points in group.points:
        spline = curve.splines.new("POLY")
        spline.points.add(len(points) - 1)
        co = np.column_stack([points, np.ones(len(points))]).astype(np.float32)
        spline.points.foreach_set("co", co.ravel())
        spline.use_cyclic_u = group.skeleton == "region"
    return curve


def _remove(block):
    if isinstance(block, bpy.types.Object):
        bpy.data.objects.remove(block)
    elif isinstance(block, bpy.types.Mesh):
        bpy.data.meshes.remove(block)
    elif isinstance(block, bpy.types.Curve):
        bpy.data.curves.remove(block)
    elif isinstance(block, bpy.types.Material):
        bpy.data.materials.remove(block)


def find_collection(scene):
    """The collection of the last run in *scene*, or None."""
    collection = bpy.data.collections.get(COLLECTION_NAME)
    if collection is None or RUN_PROPERTY not in collection:
        return None
    return collection


def _clear_collection(collection):
    """Remove a previous run's objects, and their data when nothing else uses it."""
    for obj in list(collection.objects):
        if TYPE_PROPERTY not in obj:
            continue  # something the artist put there stays
        data = obj.data
        bpy.data.objects.remove(obj)
        if data is not None and data.users == 0:
            _remove(data)


def apply_ecosystem(context, plan, prepared):
    """Write *prepared* into bpy.data. Returns the collection. On failure removes what it made
    and re-raises, leaving the file as it was."""
    scene = context.scene
    source = bpy.data.objects.get(plan.source_name)
    if prepared.attributes and (source is None or source.type != "MESH"):
        raise ValueError(f"'{plan.source_name}' is gone: it was deleted while the ecosystem grew")
    made = []
    try:
        # ---- new data-blocks, nothing switched yet ----
        bevel = 0.25 * float(min(plan.cell_size))
        datas = []
        for group in prepared.types:
            material = _type_material(group.name, group.colour, made)
            data = _points_mesh(group) if group.skeleton == "point" else _skeleton_curve(group, bevel)
            made.append(data)
            data.materials.append(material)
            datas.append(data)
        terrain_mesh = None
        if prepared.attributes:
            if len(source.data.vertices) != len(next(iter(prepared.attributes.values()))):
                raise ValueError(f"'{source.name}' changed while the ecosystem grew")
            terrain_mesh = source.data.copy()
            made.append(terrain_mesh)
            for name in [a.name for a in terrain_mesh.attributes if a.name.startswith(ATTRIBUTE_PREFIX)]:
                terrain_mesh.attributes.remove(terrain_mesh.attributes[name])  # a previous run's
            for name, values in prepared.attributes.items():
                kind = "FLOAT_VECTOR" if values.ndim == 2 else "FLOAT"
                attribute = terrain_mesh.attributes.new(name, kind, "POINT")
                attribute.data.foreach_set("vector" if kind == "FLOAT_VECTOR" else "value", values.ravel())
    except Exception:
        for block in reversed(made):
            _remove(block)
        raise

    # ---- switch over ----
    collection = find_collection(scene)
    if collection is None:
        collection = bpy.data.collections.new(COLLECTION_NAME)
    else:
        _clear_collection(collection)
    if collection not in _all_children(scene.collection):
        scene.collection.children.link(collection)
    collection[RUN_PROPERTY] = json.dumps(plan.scene)
    collection[SOURCE_PROPERTY] = plan.source_name
    for group, data in zip(prepared.types, datas, strict=True):
        obj = bpy.data.objects.new(OBJECT_PREFIX + group.name, data)
        collection.objects.link(obj)
        obj[TYPE_PROPERTY] = group.name
        obj[SKELETON_PROPERTY] = group.skeleton
        obj[IDS_PROPERTY] = group.ids
        obj[AGES_PROPERTY] = group.ages
        obj[FITNESS_PROPERTY] = group.fitness
        obj[FORCED_PROPERTY] = [int(f) for f in group.forced]
        obj.color = (*group.colour[:3], 1.0)
    if terrain_mesh is not None:
        old = source.data
        name = old.name
        source.data = terrain_mesh
        if old.users == 0:
            bpy.data.meshes.remove(old)
        terrain_mesh.name = name
    return collection


def _all_children(collection):
    found = []
    for child in collection.children:
        found.append(child)
        found.extend(_all_children(child))
    return found
