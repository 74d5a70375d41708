"""The ecosystem on the Blender side, the writing half: a finished run -> bpy data
(docs/ecosystem-addon.md). What a run reads (the terrain, the previous run's objects, the current
strokes, the fitness mask, the events) is ``ecosystem_inputs``.

As for the erosion (erosion_build), Grow Ecosystem can fail or be cancelled without touching the
file:

* ``prepare_result()`` turns the engine's result into plain arrays: per object type the
  skeletons' points on the terrain with their ids, ages, fitness and forced flags, the
  environment's fields at the terrain mesh's vertices (the grid's own samples when the mesh is
  that grid, else bilinear samples), and the currents as arrows on a coarse grid.
* ``apply_ecosystem()`` writes them: the collection "Atoll Ecosystem" with one object per type
  (point skeletons as the vertices of a mesh, curves as open poly splines, regions as closed
  ones), a material per type in its display colour, the arrows "Eco Currents", the POINT
  attributes ``eco_<material>`` and ``eco_current`` on the terrain mesh, the time the run ended,
  and the material "Atoll Ecosystem Materials" that shows the materials (on the terrain with
  Show Materials, as an object-level override of its material slots: the mesh keeps its own).
  A previous run's objects and attributes are replaced; new data-blocks are made first and
  removed again if anything fails.

The engine runs between the two (ui.ops): nothing here runs it.
"""

import colorsys
import json
import math
from dataclasses import dataclass, field

import bpy
import numpy as np

from . import erosion_build, scene_build

COLLECTION_NAME = "Atoll Ecosystem"
RUN_PROPERTY = "atoll_ecosystem"  # on the collection: the ecosystem section of the run (JSON)
SOURCE_PROPERTY = "atoll_ecosystem_terrain"  # on the collection: the name of the terrain object
TIME_PROPERTY = "atoll_ecosystem_time"  # on the collection: the simulated time the run ended [s]
TYPE_PROPERTY = "atoll_ecosystem_type"  # on each object: the object type it shows
SKELETON_PROPERTY = "atoll_ecosystem_skeleton"  # 'point', 'curve' or 'region'
IDS_PROPERTY = "atoll_ecosystem_ids"  # per vertex (points) or spline (curves, regions), in order
AGES_PROPERTY = "atoll_ecosystem_ages"  # [s]
FITNESS_PROPERTY = "atoll_ecosystem_fitness"
FORCED_PROPERTY = "atoll_ecosystem_forced"
CENTRES_PROPERTY = "atoll_ecosystem_centres"  # curves, regions: x0, y0, x1, y1 ... of each spline as written [m]
PART_PROPERTY = "atoll_ecosystem_part"  # on the objects of a run that show no type ('currents')
FORCED_ATTRIBUTE = "eco_forced"  # BOOLEAN POINT attribute of a points mesh: kept whatever its fitness
ATTRIBUTE_PREFIX = "eco_"  # the terrain's fields: eco_<material> [amount/m²], eco_current [m/s]
CURRENT_ATTRIBUTE = "eco_current"
MATERIAL_PREFIX = "Atoll Eco "
OBJECT_PREFIX = "Eco "
CURRENTS_OBJECT = "Eco Currents"
MATERIALS_MATERIAL = "Atoll Ecosystem Materials"
OVERRIDE_PROPERTY = "atoll_ecosystem_material_slots"  # on the terrain: the slots Show Materials overrides
ADDED_SLOT_PROPERTY = "atoll_ecosystem_material_slot_added"  # on the terrain: it had no slot, one was added
MASK_ATTRIBUTE = "eco_mask"  # the artist's fitness mask λ on the terrain (an input, never replaced)

# The arrows of the currents: at most ARROWS_PER_SIDE along the grid's longer side, one per coarse
# cell where the speed is at least ARROW_MIN_FRACTION of the fastest arrow's.
ARROWS_PER_SIDE = 24
ARROW_MIN_FRACTION = 0.05

# The material that shows the materials: a colour per material, by a word of its name; others
# get colours of their own. Linear RGB.
MATERIAL_COLOURS = (
    ("coral_rock", (0.86, 0.83, 0.76)),  # dead coral: bone white
    ("sand", (0.80, 0.66, 0.42)),  # beige
    ("polyp", (0.90, 0.32, 0.42)),  # coral pink
    ("coral", (0.90, 0.32, 0.42)),
    ("lime", (0.80, 0.79, 0.70)),  # limestone: pale cream
    ("pebble", (0.48, 0.46, 0.43)),  # light grey
    ("rock", (0.22, 0.22, 0.23)),  # grey
    ("nutrient", (0.28, 0.38, 0.08)),  # olive
    ("humid", (0.10, 0.22, 0.12)),  # damp ground: dark green
    ("alga", (0.10, 0.42, 0.14)),  # green
    ("mud", (0.20, 0.14, 0.08)),  # brown
    ("silt", (0.35, 0.30, 0.22)),
)
MATERIALS_BASE_COLOUR = (0.16, 0.15, 0.14)  # where no material is
# A material shows its full colour from the MATERIAL_FULL_PERCENTILE percentile of its amounts that
# are at least MATERIAL_FLOOR of its largest (transport leaves traces of every material far away).
MATERIAL_FULL_PERCENTILE = 98.0
MATERIAL_FLOOR = 0.01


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

    @property
    def centres(self):
        """Per object the mean of its points' XY, flat (x0, y0, x1, y1 ...) [m]."""
        return [float(v) for points in self.points for v in points[:, :2].mean(axis=0)]


@dataclass
class CurrentArrows:
    """The currents as arrows: 4 vertices per arrow (tail, tip, two barbs) and 3 edges."""

    vertices: np.ndarray  # (4 k, 3) float32, world [m]
    edges: np.ndarray  # (3 k, 2) int32
    speed: np.ndarray  # (4 k,) float32: each vertex's arrow's speed [m/s]


@dataclass
class PreparedEcosystem:
    """A finished run ready to write: the objects by type, the terrain's attributes, the arrows."""

    types: list  # TypeObjects, in the order the types first appear
    attributes: dict = field(default_factory=dict)  # name -> (n,) or (n, 3) float32 per terrain vertex
    summary: str = ""
    time: float = 0.0  # the simulated time the run ended [s]
    arrows: object = None  # CurrentArrows, or None (none asked for, or no current)
    scales: dict = field(default_factory=dict)  # material -> the amount that shows its full colour


def _vertex_fields(result, plan):
    """The materials and currents at the terrain mesh's vertices: ``{name: array}``."""
    ny, nx = result.height.shape
    fields = {f"{ATTRIBUTE_PREFIX}{name}": np.asarray(values) for name, values in result.materials.items()}
    currents = np.asarray(result.currents)
    if plan.vertex_xy is None:  # vertex k = j * nx + i is sample (i, j)
        if plan.vertex_count != nx * ny:
            raise ValueError(f"the run's grid ({nx} x {ny}) is not the mesh's {plan.vertex_count} vertices")
        out = {name: values.reshape(-1).astype(np.float32) for name, values in fields.items()}
        flat = currents.reshape(-1, 2)
    else:
        xy = np.asarray(plan.vertex_xy, dtype=np.float64)
        out = {name: bilinear(values, result.origin, result.cell_size, xy).astype(np.float32) for name, values in fields.items()}
        flat = bilinear(currents, result.origin, result.cell_size, xy)
    out[CURRENT_ATTRIBUTE] = np.column_stack([flat, np.zeros(len(flat))]).astype(np.float32)
    for name, values in out.items():
        if not np.isfinite(values).all():
            raise ValueError(f"the run's field '{name}' has non-finite values")
    return out


def current_arrows(currents, base_height, water_level, origin, cell_size, per_side=ARROWS_PER_SIDE):
    """The currents ((ny, nx, 2) [m/s]) as arrows on a coarse grid of at most *per_side* cells along
    the longer side, one at the centre of each coarse cell whose speed is at least
    ARROW_MIN_FRACTION of the fastest, pointing downstream, as long as 0.8 of a coarse cell at the
    fastest; they float at the water surface, or on the ground where it is above the water. None
    when the water does not move."""
    currents = np.asarray(currents, dtype=np.float64)
    ny, nx = currents.shape[:2]
    stride = max(1, math.ceil(max(nx, ny) / per_side))
    jj, ii = np.arange(stride // 2, ny, stride), np.arange(stride // 2, nx, stride)
    v = currents[np.ix_(jj, ii)].reshape(-1, 2)
    speed = np.hypot(v[:, 0], v[:, 1])
    speed = np.where(np.isfinite(speed), speed, 0.0)
    fastest = float(speed.max()) if len(speed) else 0.0
    if not fastest > 0.0:
        return None
    keep = speed >= ARROW_MIN_FRACTION * fastest
    gi, gj = np.meshgrid(ii, jj)
    xy = np.column_stack([origin[0] + gi.ravel() * cell_size[0], origin[1] + gj.ravel() * cell_size[1]])[keep]
    ground = np.asarray(base_height, dtype=np.float64)[np.ix_(jj, ii)].ravel()[keep]
    v, speed = v[keep], speed[keep]
    step = float(min(cell_size))
    length = 0.8 * stride * step * speed / fastest
    d = v / speed[:, None]
    n = np.column_stack([-d[:, 1], d[:, 0]])
    tail = xy - 0.5 * length[:, None] * d
    tip = xy + 0.5 * length[:, None] * d
    barb = tip - 0.3 * length[:, None] * d
    left, right = barb + 0.15 * length[:, None] * n, barb - 0.15 * length[:, None] * n
    z = np.maximum(ground, float(water_level)) + 0.5 * step
    k = len(xy)
    vertices = np.stack([tail, tip, left, right], axis=1).reshape(-1, 2)
    vertices = np.column_stack([vertices, np.repeat(z, 4)]).astype(np.float32)
    first = 4 * np.arange(k, dtype=np.int32)[:, None, None]
    edges = (first + np.array([[0, 1], [1, 2], [1, 3]], dtype=np.int32)[None]).reshape(-1, 2)
    return CurrentArrows(vertices, edges, np.repeat(speed, 4).astype(np.float32))


def material_scales(attributes):
    """Per material the amount that shows its full colour: the MATERIAL_FULL_PERCENTILE percentile of
    its amounts at the terrain's vertices that are at least MATERIAL_FLOOR of its largest (1 when it
    has none)."""
    scales = {}
    for name, values in attributes.items():
        if name == CURRENT_ATTRIBUTE or not name.startswith(ATTRIBUTE_PREFIX) or np.ndim(values) != 1:
            continue
        values = np.asarray(values, dtype=np.float64)
        largest = float(values.max()) if len(values) else 0.0
        top = float(np.percentile(values[values >= MATERIAL_FLOOR * largest], MATERIAL_FULL_PERCENTILE)) if largest > 0 else 0
        scales[name[len(ATTRIBUTE_PREFIX) :]] = top if top > 0.0 else 1.0
    return scales


def prepare_result(plan, result, attributes=True, show_currents=None):
    """The engine's EcosystemResult as a PreparedEcosystem (no bpy.data writes). *attributes*: the
    terrain's fields at its vertices (off when the terrain is gone: objects only); *show_currents*:
    the arrows (None: as the plan says). Raises ValueError."""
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
    fields = _vertex_fields(result, plan) if attributes else {}
    show = plan.show_currents if show_currents is None else show_currents
    arrows = current_arrows(result.currents, base, float(result.water_level), result.origin, result.cell_size) if show else None
    counts = ", ".join(f"{len(g.ids)} {g.name}" for g in by_type.values()) or "no objects"
    iterations = len(result.reports)
    summary = f"{iterations} iteration{'' if iterations == 1 else 's'}: {counts}"
    if plan.notes:
        summary += " (" + "; ".join(plan.notes) + ")"
    return PreparedEcosystem(
        types=list(by_type.values()),
        attributes=fields,
        summary=summary,
        time=float(result.time),
        arrows=arrows,
        scales=material_scales(fields),
    )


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


def _set_boolean_attribute(mesh, name, values):
    attribute = mesh.attributes.new(name, "BOOLEAN", "POINT")
    attribute.data.foreach_set("value", np.asarray(values, dtype=bool))


def _points_mesh(group):
    """A mesh whose vertices are the type's points, with POINT attributes eco_id, eco_age,
    eco_fitness and eco_forced (they follow the vertices when the artist edits the mesh)."""
    mesh = bpy.data.meshes.new(OBJECT_PREFIX + group.name)
    co = np.concatenate(group.points).astype(np.float32)
    mesh.vertices.add(len(co))
    mesh.vertices.foreach_set("co", co.ravel())
    mesh.update()
    erosion_build.set_point_attribute(mesh, "eco_id", np.array(group.ids), "INT")
    erosion_build.set_point_attribute(mesh, "eco_age", np.array(group.ages))
    erosion_build.set_point_attribute(mesh, "eco_fitness", np.array(group.fitness))
    _set_boolean_attribute(mesh, FORCED_ATTRIBUTE, group.forced)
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


def _arrows_mesh(arrows):
    """The arrows as a mesh of edges with the POINT attribute eco_speed [m/s]."""
    mesh = bpy.data.meshes.new(CURRENTS_OBJECT)
    mesh.vertices.add(len(arrows.vertices))
    mesh.vertices.foreach_set("co", arrows.vertices.ravel())
    mesh.edges.add(len(arrows.edges))
    mesh.edges.foreach_set("vertices", arrows.edges.ravel())
    mesh.update()
    erosion_build.set_point_attribute(mesh, "eco_speed", arrows.speed)
    return mesh


def material_colour(name, index):
    """The colour that shows material *name* (the *index*-th of the definitions), linear RGB."""
    lower = name.lower()
    for word, colour in MATERIAL_COLOURS:
        if word in lower:
            return colour
    r, g, b = colorsys.hsv_to_rgb((0.13 + 0.618034 * index) % 1.0, 0.55, 0.7)
    return (r, g, b)


def _build_materials_material(name, scales):
    """A Cycles material *name* that shows the materials: per material an Attribute node reading
    ``eco_<material>``, divided by its scale (clamped to 0 ... 1), mixes its colour over the
    colours before it, from MATERIALS_BASE_COLOUR; a Principled BSDF renders the mix."""
    material, tree = scene_build._fresh_node_tree(name)
    output = tree.nodes.new("ShaderNodeOutputMaterial")
    output.location = (300 * len(scales) + 600, 0)
    bsdf = tree.nodes.new("ShaderNodeBsdfPrincipled")
    bsdf.location = (300 * len(scales) + 300, 0)
    tree.links.new(bsdf.outputs["BSDF"], output.inputs["Surface"])
    scene_build._set_input(bsdf, "Roughness", 0.9)
    colour = MATERIALS_BASE_COLOUR
    for index, (material_name, scale) in enumerate(scales.items()):
        x = 300 * index
        amount = scene_build._attribute_node(tree, ATTRIBUTE_PREFIX + material_name, (x - 300, -300)).outputs["Fac"]
        share = scene_build._math(tree, "DIVIDE", (x - 150, -300), amount, float(scale))
        share.use_clamp = True
        share.label = f"{material_name} / {scale:.3g}"
        colour = scene_build._mix(
            tree, (x, 0), material_name, share.outputs["Value"], colour, material_colour(material_name, index)
        )
    if isinstance(colour, bpy.types.NodeSocket):
        tree.links.new(colour, bsdf.inputs["Base Color"])
    else:
        bsdf.inputs["Base Color"].default_value = (*colour, 1.0)
    material.diffuse_color = (*MATERIALS_BASE_COLOUR, 1.0)
    material["atoll_ecosystem_scales"] = json.dumps(scales)
    return material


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
        if TYPE_PROPERTY not in obj and PART_PROPERTY not in obj:
            continue  # something the artist put there stays
        data = obj.data
        bpy.data.objects.remove(obj)
        if data is not None and data.users == 0:
            _remove(data)


def apply_ecosystem(context, plan, prepared, show_materials=False):
    """Write *prepared* into bpy.data. Returns the collection. *show_materials*: the terrain shows
    the materials (else it keeps what it showed). On failure removes what it made and re-raises,
    leaving the file as it was."""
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
        arrows = None
        if prepared.arrows is not None:
            arrows = _arrows_mesh(prepared.arrows)
            made.append(arrows)
        terrain_mesh = None
        if prepared.attributes:
            if len(source.data.vertices) != len(next(iter(prepared.attributes.values()))):
                raise ValueError(f"'{source.name}' changed while the ecosystem grew")
            terrain_mesh = source.data.copy()
            made.append(terrain_mesh)
            for name in [a.name for a in terrain_mesh.attributes if a.name.startswith(ATTRIBUTE_PREFIX)]:
                if name == MASK_ATTRIBUTE:
                    continue  # the artist's fitness mask, an input
                terrain_mesh.attributes.remove(terrain_mesh.attributes[name])  # a previous run's
            for name, values in prepared.attributes.items():
                kind = "FLOAT_VECTOR" if values.ndim == 2 else "FLOAT"
                attribute = terrain_mesh.attributes.new(name, kind, "POINT")
                attribute.data.foreach_set("vector" if kind == "FLOAT_VECTOR" else "value", values.ravel())
        shows = None
        if prepared.attributes and (show_materials or bpy.data.materials.get(MATERIALS_MATERIAL) is not None):
            shows = _build_materials_material(MATERIALS_MATERIAL + " (new)", prepared.scales)
            made.append(shows)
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
    collection[TIME_PROPERTY] = float(prepared.time)
    for group, data in zip(prepared.types, datas, strict=True):
        obj = bpy.data.objects.new(OBJECT_PREFIX + group.name, data)
        collection.objects.link(obj)
        obj[TYPE_PROPERTY] = group.name
        obj[SKELETON_PROPERTY] = group.skeleton
        obj[IDS_PROPERTY] = group.ids
        obj[AGES_PROPERTY] = group.ages
        obj[FITNESS_PROPERTY] = group.fitness
        obj[FORCED_PROPERTY] = [int(f) for f in group.forced]
        if group.skeleton != "point":
            obj[CENTRES_PROPERTY] = group.centres
        obj.color = (*group.colour[:3], 1.0)
    if arrows is not None:
        obj = bpy.data.objects.new(CURRENTS_OBJECT, arrows)
        collection.objects.link(obj)
        obj[PART_PROPERTY] = "currents"
        obj.color = (0.2, 0.6, 1.0, 1.0)
    if terrain_mesh is not None:
        old = source.data
        name = old.name
        source.data = terrain_mesh
        if old.users == 0:
            bpy.data.meshes.remove(old)
        terrain_mesh.name = name
    if shows is not None:
        old = bpy.data.materials.get(MATERIALS_MATERIAL)
        if old is not None:
            old.user_remap(shows)
            bpy.data.materials.remove(old)
        shows.name = MATERIALS_MATERIAL
        if show_materials:
            for obj in bpy.data.objects:
                if OVERRIDE_PROPERTY in obj and obj != source:
                    _show_off(obj)  # a terrain an earlier run showed them on
            _show_on(source, shows)
    return collection


def _all_children(collection):
    found = []
    for child in collection.children:
        found.append(child)
        found.extend(_all_children(child))
    return found


# --------------------------------------------------------------------------------------
# The fitness mask
# --------------------------------------------------------------------------------------


def has_fitness_mask(obj):
    """Whether mesh object *obj* has a usable fitness mask: a FLOAT attribute ``eco_mask`` on its vertices."""
    attribute = obj.data.attributes.get(MASK_ATTRIBUTE) if obj is not None and obj.type == "MESH" else None
    return attribute is not None and attribute.domain == "POINT" and attribute.data_type == "FLOAT"


def add_fitness_mask(obj):
    """Give mesh object *obj* the fitness mask ``eco_mask``, 1 at every vertex, as its active
    attribute. An ``eco_mask`` of another type or domain is replaced: returns what it was
    ("BYTE_COLOR on CORNER"), else ""."""
    mesh = obj.data
    replaced = ""
    old = mesh.attributes.get(MASK_ATTRIBUTE)
    if old is not None:
        replaced = f"{old.data_type} on {old.domain}"
        mesh.attributes.remove(old)
    attribute = mesh.attributes.new(MASK_ATTRIBUTE, "FLOAT", "POINT")
    attribute.data.foreach_set("value", np.ones(len(mesh.vertices), dtype=np.float32))
    mesh.attributes.active = mesh.attributes[MASK_ATTRIBUTE]
    mesh.update()
    return replaced


# --------------------------------------------------------------------------------------
# Show Materials
# --------------------------------------------------------------------------------------


def _show_on(obj, material):
    """Show *material* on every material slot of *obj* through object-level slot links (the mesh
    keeps its own materials); a mesh without slots gets one, empty. Idempotent."""
    if OVERRIDE_PROPERTY not in obj:
        if len(obj.material_slots) == 0:
            obj.data.materials.append(None)
            obj[ADDED_SLOT_PROPERTY] = 1
        obj[OVERRIDE_PROPERTY] = [index for index, slot in enumerate(obj.material_slots) if slot.link == "DATA"]
    for index in obj[OVERRIDE_PROPERTY]:
        if index < len(obj.material_slots):
            slot = obj.material_slots[index]
            slot.link = "OBJECT"
            slot.material = material


def _show_off(obj):
    """Undo _show_on: the slots link to the mesh's own materials again; an added slot goes."""
    if OVERRIDE_PROPERTY not in obj:
        return
    for index in obj[OVERRIDE_PROPERTY]:
        if index < len(obj.material_slots):
            slot = obj.material_slots[index]
            slot.material = None
            slot.link = "DATA"
    if obj.get(ADDED_SLOT_PROPERTY) and obj.type == "MESH" and len(obj.data.materials) and obj.data.materials[-1] is None:
        obj.data.materials.pop()
        obj.data = obj.data  # re-assigning the data brings the object's slot count in line with it
    for name in (OVERRIDE_PROPERTY, ADDED_SLOT_PROPERTY):
        if name in obj:
            del obj[name]


def _terrain_attributes(mesh):
    """The terrain's eco_<material> FLOAT POINT attributes: ``{name: values}``."""
    out = {}
    for attribute in mesh.attributes:
        if attribute.name.startswith(ATTRIBUTE_PREFIX) and attribute.domain == "POINT" and attribute.data_type == "FLOAT":
            if attribute.name == MASK_ATTRIBUTE:
                continue
            values = np.zeros(len(attribute.data), dtype=np.float32)
            attribute.data.foreach_get("value", values)
            out[attribute.name] = values
    return out


def show_materials(context, on):
    """Show the materials of the last run on its terrain (*on*), or its own material again. Without
    a run (or when its terrain is gone) there is nothing to show and nothing changes."""
    collection = find_collection(context.scene)
    terrain = bpy.data.objects.get(str(collection.get(SOURCE_PROPERTY, ""))) if collection is not None else None
    for obj in bpy.data.objects:
        if OVERRIDE_PROPERTY in obj and (not on or obj != terrain):
            _show_off(obj)
    if not on or terrain is None or terrain.type != "MESH":
        return None
    material = bpy.data.materials.get(MATERIALS_MATERIAL)
    if material is None:
        attributes = _terrain_attributes(terrain.data)
        if not attributes:
            return None
        material = _build_materials_material(MATERIALS_MATERIAL, material_scales(attributes))
    _show_on(terrain, material)
    return material
