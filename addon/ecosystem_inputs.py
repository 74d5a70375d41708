"""What Grow Ecosystem reads from the Blender file: the terrain, the parameters and what the artist
made there, as the run's inputs (docs/ecosystem-addon.md). Nothing here changes bpy.data.

``plan_ecosystem()`` reads everything into an ``EcosystemPlan``: the scene's ``ecosystem`` section
and the terrain's height grid, with

* the objects of the previous run on the same terrain (Continue), read back from the objects of
  the collection "Atoll Ecosystem" as they are now: point skeletons from the vertices of each
  type's points mesh (their ``eco_id``, ``eco_age`` and ``eco_forced`` attributes follow the
  vertices through edits), curves and regions from the splines of each type's curve object (each
  spline takes the age and forced flag of the spline it was, matched in order and by place when
  splines were deleted or added); world coordinates, as the terrain's grid is; and the time that
  run ended;
* the current strokes of the Atoll Sketch's ``currents`` layer;
* the fitness mask λ: the terrain's float vertex attribute ``eco_mask``, on the terrain's grid;
* the geomorphic events of the sidebar's list.

Every refusal is an ``EcosystemInputError`` naming the object, the layer, the attribute or the
event, and what to do. ``explain_error()`` says which Blender object or event an engine error about
``ecosystem.objects[k]``, ``ecosystem.currents.strokes[k]`` or ``ecosystem.events[k]`` is about.
"""

import math
import os
import re
from dataclasses import dataclass, field

import bpy
import numpy as np

from . import ecosystem_build, engine, erosion_build, exaggeration, sketch

MASK_ATTRIBUTE = ecosystem_build.MASK_ATTRIBUTE  # the fitness mask λ on the terrain: FLOAT, POINT domain, 0 ... 1

# When a curve object has more or fewer splines than the run wrote, a spline and the one it was may
# lie at most 2 x SPLINE_PENALTY x the terrain's diagonal apart (centre to centre): farther, it is a
# new object and the other one was deleted.
SPLINE_PENALTY = 0.1

# The section's limits (docs/scene-file.md, the ecosystem section), checked before a run.
MAX_ITERATIONS = 10000
MAX_SPAWNS = 1000

#: Geomorphic event kinds (docs/ecosystem.md): (identifier, label, description, the fields it uses).
EVENT_KINDS = (
    ("WATER_LEVEL", "Water Level", "The water level rises (amount > 0) or falls by the amount [m]", ("amount",)),
    ("SUBSIDENCE", "Subsidence", "The ground sinks (amount < 0) or rises around a centre [m]", ("amount", "centre", "sigma")),
    ("STORM", "Storm", "A wind blows the water around a centre at full force from start to end", ("centre", "sigma", "wind")),
    ("TEMPERATURE", "Temperature", "The water's surface temperature changes by the amount [°C]", ("amount",)),
)
EVENT_FIELDS = {kind: fields for kind, _, _, fields in EVENT_KINDS}
EVENT_LABELS = {kind: label for kind, label, _, _ in EVENT_KINDS}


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
    mask: object = None  # float32 (ny, nx) in [0, 1] on the grid, or None
    vertex_count: int = 0  # the terrain mesh's vertices
    vertex_xy: object = None  # (n, 2) world XY of its vertices when they are not the grid's samples
    object_sources: list = field(default_factory=list)  # per section object: which Blender object it came from
    notes: list = field(default_factory=list)  # what was read besides the terrain, for the report
    strokes_source: str = ""  # the sketch and layer the current strokes came from
    show_currents: bool = True

    @property
    def height(self):
        return self.grid.height

    @property
    def origin(self):
        return tuple(self.grid.origin)

    @property
    def cell_size(self):
        return tuple(self.grid.cell_size)

    @property
    def section(self):
        return self.scene["ecosystem"]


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


def _plural(count, word):
    return f"{count} {word}{'' if count == 1 else 's'}"


def plan_ecosystem(context, obj, values, events=()):
    """Read *obj* (an Atoll island or any terrain mesh), *values* (the operator's flat parameters)
    and *events* (``ui.props.event_values``) into an EcosystemPlan. Raises ValueError naming the
    problem; bpy.data is not changed."""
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
    notes = []
    where = ""
    if values.get("use_current_strokes", True):
        strokes, where = current_strokes(context, values.get("current_speed", 1.0), values.get("current_sigma", 10.0))
        if strokes:
            section["currents"] = {"strokes": strokes}
            notes.append(f"{_plural(len(strokes), 'current stroke')} from {where}")
    listed = section_events(events)
    if listed:
        section["events"] = listed
        notes.append(_plural(len(listed), "event"))
    sources = []
    if values.get("continue_run", True):
        collection = ecosystem_build.find_collection(context.scene)
        if collection is not None and collection.get(ecosystem_build.SOURCE_PROPERTY) == obj.name:
            objects, sources = continued_objects(collection, grid)
            section["objects"] = objects
            section["start_time"] = previous_end_time(collection)
            notes.append(f"continued {_plural(len(objects), 'object')} from t = {section['start_time']:g} s")
    mask = fitness_mask(context, obj, grid) if values.get("use_fitness_mask", True) else None
    if mask is not None:
        notes.append(f"fitness mask '{MASK_ATTRIBUTE}'")
    ny, nx = grid.shape
    count = len(obj.data.vertices)
    vertex_xy = None
    if not (grid.kind == "GRID" and count == nx * ny):  # the fields are sampled at the vertices' XY
        m = np.array(obj.matrix_world, dtype=np.float64)
        vertex_xy = (erosion_build.mesh_positions(obj.data) @ m[:3, :3].T + m[:3, 3])[:, :2]
    return EcosystemPlan(
        scene={"ecosystem": section},
        grid=grid,
        source_name=obj.name,
        water_level=water_level,
        definitions_note=note,
        mask=mask,
        vertex_count=count,
        vertex_xy=vertex_xy,
        object_sources=sources,
        notes=notes,
        strokes_source=where,
        show_currents=bool(values.get("show_currents", True)),
    )


_PATH = re.compile(r"^ecosystem\.(objects|events|currents\.strokes)\[(\d+)\]")


def explain_error(plan, error):
    """The engine's message for *error*, with the Blender object, stroke or event it is about when
    its path is ``ecosystem.objects[k]``, ``ecosystem.events[k]`` or ``ecosystem.currents.strokes[k]``."""
    message = str(error)
    if message.startswith("ecosystem.currents.curve"):  # the strokes' raster: its cells follow σ
        return f"{message}: the current strokes are too narrow for the terrain; widen Stroke Width σ"
    match = _PATH.match(message)
    if match is None:
        return message
    kind, index = match.group(1), int(match.group(2))
    if kind == "objects" and index < len(plan.object_sources):
        return f"Continue: {plan.object_sources[index]}: {message} (or turn Continue off to start afresh)"
    if kind == "events":
        events = plan.section.get("events", [])
        if index < len(events):
            label = EVENT_LABELS.get(events[index]["kind"].upper(), events[index]["kind"])
            return f"Event {index + 1} ({label}): {message}"
    if kind == "currents.strokes" and plan.strokes_source:
        return f"Current stroke {index} of {plan.strokes_source}: {message}"
    return message


# --------------------------------------------------------------------------------------
# Continue: the previous run's objects as they are now
# --------------------------------------------------------------------------------------


def previous_end_time(collection):
    """The simulated time [s] the run that wrote *collection* ended at (0 when it does not say)."""
    value = collection.get(ecosystem_build.TIME_PROPERTY, 0.0)
    value = float(value) if isinstance(value, (int, float)) else 0.0
    return value if np.isfinite(value) and value > 0.0 else 0.0


def _terrain_bounds(grid):
    ny, nx = grid.shape
    x0, y0 = float(grid.origin[0]), float(grid.origin[1])
    return x0, x0 + (nx - 1) * float(grid.cell_size[0]), y0, y0 + (ny - 1) * float(grid.cell_size[1])


def _inside(points, grid, where):
    """*points* (n, 2) held within the terrain: a point off it by float rounding is put on its
    edge, one farther out is refused, naming *where*."""
    x0, x1, y0, y1 = _terrain_bounds(grid)
    slack = 1e-3 * float(min(grid.cell_size))
    if not np.isfinite(points).all():
        raise EcosystemInputError(f"Continue: {where} has a non-finite coordinate")
    out = (points[:, 0] < x0 - slack) | (points[:, 0] > x1 + slack) | (points[:, 1] < y0 - slack) | (points[:, 1] > y1 + slack)
    if out.any():
        x, y = points[int(np.argmax(out))]
        raise EcosystemInputError(
            f"Continue: {where} lies at ({x:.1f}, {y:.1f}) m, outside the terrain "
            f"([{x0:.1f}, {x1:.1f}] x [{y0:.1f}, {y1:.1f}] m): move it back onto the terrain or delete it"
        )
    return np.column_stack([np.clip(points[:, 0], x0, x1), np.clip(points[:, 1], y0, y1)])


def _world_xy(obj, local):
    m = np.array(obj.matrix_world, dtype=np.float64)
    return (np.asarray(local, dtype=np.float64).reshape(-1, 3) @ m[:3, :3].T + m[:3, 3])[:, :2]


def _point_attribute(mesh, name, kinds, dtype):
    attribute = mesh.attributes.get(name)
    if attribute is None or attribute.domain != "POINT" or attribute.data_type not in kinds:
        return None
    values = np.zeros(len(attribute.data), dtype=dtype)
    if len(values):
        attribute.data.foreach_get("value", values)
    return values


def _stored(obj, name, count, kind):
    """A per-object list property of *obj* as an array, or None when it is missing or not *count* long."""
    value = obj.get(name)
    try:
        values = np.asarray(list(value), dtype=kind) if value is not None else None
    except (TypeError, ValueError):
        return None
    return values if values is not None and (count is None or len(values) == count) else None


def _point_objects(obj, grid):
    """The point skeletons of a points mesh: ``[(points (1, 2), age, forced, where)]``. A vertex
    keeps its object's age and forced flag through edits (they are vertex attributes); a vertex
    the artist added (no id, or a copy of another vertex's id) is a new object placed by the
    artist: age 0, forced."""
    mesh = obj.data
    n = len(mesh.vertices)
    if n == 0:
        return []
    xy = _world_xy(obj, erosion_build.mesh_positions(mesh))
    ids = _point_attribute(mesh, "eco_id", ("INT",), np.int32)
    ages = _point_attribute(mesh, "eco_age", ("FLOAT",), np.float32)
    forced = _point_attribute(mesh, ecosystem_build.FORCED_ATTRIBUTE, ("BOOLEAN",), bool)
    if ids is None:
        ids = np.zeros(n, dtype=np.int32)
    if ages is None:
        ages = np.zeros(n, dtype=np.float32)
    if forced is None:  # an older file: the flags by id from the object's list
        stored_ids = _stored(obj, ecosystem_build.IDS_PROPERTY, None, np.int64)
        stored_forced = _stored(obj, ecosystem_build.FORCED_PROPERTY, None, np.int64)
        by_id = dict(zip(stored_ids.tolist(), stored_forced.tolist(), strict=False)) if stored_ids is not None else {}
        forced = np.array([bool(by_id.get(int(i), 0)) for i in ids])
    seen = set()
    out = []
    for k in range(n):
        where = f"'{obj.name}' vertex {k}"
        point = _inside(xy[k : k + 1], grid, where)
        new = int(ids[k]) <= 0 or int(ids[k]) in seen
        seen.add(int(ids[k]))
        age = 0.0 if new else max(float(ages[k]), 0.0)
        if not np.isfinite(age):
            raise EcosystemInputError(f"Continue: {where} has a non-finite eco_age")
        out.append((point, age, True if new else bool(forced[k]), where))
    return out


def _spline_local_points(spline):
    if spline.type == "BEZIER":
        flat = np.zeros(len(spline.bezier_points) * 3, dtype=np.float32)
        spline.bezier_points.foreach_get("co", flat)
        return flat.reshape(-1, 3)
    flat = np.zeros(len(spline.points) * 4, dtype=np.float32)
    spline.points.foreach_get("co", flat)
    return flat.reshape(-1, 4)[:, :3]


def _without_repeats(points, closed):
    """*points* (n, 2) without consecutive repeats (and, closed, a last point on the first)."""
    if len(points) == 0:
        return points
    scale = max(float(np.ptp(points, axis=0).max()), 1.0)
    keep = np.ones(len(points), dtype=bool)
    keep[1:] = np.abs(np.diff(points, axis=0)).max(axis=1) > 1e-9 * scale
    points = points[keep]
    if closed and len(points) > 1 and np.abs(points[-1] - points[0]).max() <= 1e-9 * scale:
        points = points[:-1]
    return points


def align(current, stored, penalty):
    """For each of the *current* centres (n, 2) the index of the *stored* centre (m, 2) it is, or
    None for a new one. As many as were stored: in order (moving and reshaping keep the splines'
    order). Otherwise the order-keeping match (an edit deletes and appends splines, it does not
    reorder them) of least cost: the distance of each pair, *penalty* for each centre left
    unmatched on either side."""
    n, m = len(current), len(stored)
    if n == m:
        return list(range(n))
    if n == 0 or m == 0:
        return [None] * n
    distance = np.linalg.norm(current[:, None, :] - stored[None, :, :], axis=2)
    j = np.arange(m + 1, dtype=np.float64)
    row = j * penalty  # the first j stored centres unmatched
    matched = np.zeros((n + 1, m + 1), dtype=bool)  # reached by a match (else: current i is new)
    from_left = np.zeros((n + 1, m + 1), dtype=bool)  # reached by leaving stored j unmatched
    tolerance = 1e-9 * penalty * (m + n + 1)  # the scan below rounds; ties keep the match
    for i in range(1, n + 1):
        new = row + penalty
        pair = np.full(m + 1, np.inf)
        pair[1:] = row[:-1] + distance[i - 1]
        best = np.minimum(new, pair)
        matched[i] = pair < new
        scan = j * penalty + np.minimum.accumulate(best - j * penalty)  # min(best[j], scan[j-1] + penalty)
        from_left[i] = scan < best - tolerance
        row = scan
    out = [None] * n
    i, k = n, m
    while i > 0:
        if from_left[i, k]:
            k -= 1
        elif matched[i, k]:
            out[i - 1] = k - 1
            i, k = i - 1, k - 1
        else:
            i -= 1
    return out


def _spline_objects(obj, skeleton, grid):
    """The curve or region skeletons of a curve object: ``[(points (n, 2), age, forced, where)]``.
    Each spline is matched with the spline it was when the run wrote it (in order; by place when
    there are more or fewer now) and takes its age and forced flag; a new spline is an object the
    artist placed: age 0, forced."""
    closed = skeleton == "region"
    fewest = 3 if closed else 2
    shapes = []
    for index, spline in enumerate(obj.data.splines):
        where = f"'{obj.name}' spline {index}"
        points = _without_repeats(_world_xy(obj, _spline_local_points(spline)), closed)
        if len(points) < fewest:
            raise EcosystemInputError(
                f"Continue: {where} has {_plural(len(points), 'point')}; a {skeleton} needs at least {fewest} "
                "(delete the whole spline to remove the object)"
            )
        shapes.append((_inside(points, grid, where), where))
    ids = obj.get(ecosystem_build.IDS_PROPERTY)
    count = len(ids) if ids is not None else 0
    ages = _stored(obj, ecosystem_build.AGES_PROPERTY, count, np.float64)
    forced = _stored(obj, ecosystem_build.FORCED_PROPERTY, count, np.int64)
    centres = _stored(obj, ecosystem_build.CENTRES_PROPERTY, 2 * count, np.float64)
    if ages is None or forced is None:
        count = 0
    current = np.array([points.mean(axis=0) for points, _ in shapes]).reshape(-1, 2)
    if centres is not None:
        x0, x1, y0, y1 = _terrain_bounds(grid)
        match = align(current, centres.reshape(-1, 2), SPLINE_PENALTY * math.hypot(x1 - x0, y1 - y0) + 1e-6)
    else:  # no places stored: in order
        match = [k if k < count else None for k in range(len(shapes))]
    out = []
    for (points, where), k in zip(shapes, match, strict=True):
        if k is None or k >= count:
            out.append((points, 0.0, True, where))
        else:
            age = float(ages[k])
            out.append((points, age if np.isfinite(age) and age > 0.0 else 0.0, bool(forced[k]), where))
    return out


_KINDS = {"point": "MESH", "curve": "CURVE", "region": "CURVE"}


def continued_objects(collection, grid):
    """The objects of a previous run's *collection* as they are now, for the section's ``objects``:
    ``([{"type", "points", "forced", "age"}], [where each came from])``, the Blender objects in
    name order, each in the order of its vertices or splines. Raises EcosystemInputError."""
    objects, sources = [], []
    for obj in sorted(collection.objects, key=lambda o: o.name):
        type_name = obj.get(ecosystem_build.TYPE_PROPERTY)
        skeleton = obj.get(ecosystem_build.SKELETON_PROPERTY)
        if type_name is None or skeleton not in _KINDS:
            continue  # not a type's object (the currents' arrows, something the artist put there)
        if obj.type != _KINDS[skeleton]:
            raise EcosystemInputError(
                f"Continue: '{obj.name}' holds {skeleton} skeletons but is a {obj.type.lower()} object now "
                f"(they are read from a {_KINDS[skeleton].lower()} object): undo the conversion, delete it, "
                "or turn Continue off"
            )
        if skeleton == "point":
            items = _point_objects(obj, grid)
        else:
            items = _spline_objects(obj, skeleton, grid)
        for points, age, forced, where in items:
            objects.append({"type": str(type_name), "points": points.tolist(), "forced": bool(forced), "age": float(age)})
            sources.append(where)
    return objects, sources


# --------------------------------------------------------------------------------------
# Current strokes
# --------------------------------------------------------------------------------------


def currents_layer(context):
    """``(grease-pencil object, layer)`` whose strokes are the ecosystem's currents: the layer named
    ``currents`` (any case) of the Atoll Sketch, else of the first grease-pencil object of the scene
    with one; ``(None, None)`` when there is none."""
    name = sketch.layers().CURRENTS_LAYER
    named = context.scene.objects.get(sketch.SKETCH_NAME)
    candidates = [named] if sketch.is_sketch_candidate(named) else []
    candidates += [o for o in context.scene.objects if sketch.is_sketch_candidate(o) and o is not named]
    for obj in candidates:
        layer = obj.data.layers.get(name)
        if layer is None:
            layer = next((item for item in obj.data.layers if item.name.lower() == name.lower()), None)
        if layer is not None:
            return obj, layer
    return None, None


def current_strokes(context, speed, sigma):
    """``(strokes, where)``: the section's ``currents.strokes`` from the currents layer
    (``[{"points": [[x, y], ...], "speed", "sigma"}]``, world XY in the drawing direction), and the
    layer they came from; ``([], "")`` without a layer. Raises EcosystemInputError for an empty
    layer, a stroke of one point or one place, or a speed or σ that is not usable."""
    obj, layer = currents_layer(context)
    if obj is None:
        return [], ""
    speed, sigma = float(speed), float(sigma)
    if not np.isfinite(speed):
        raise EcosystemInputError(f"Stroke Speed {speed}: must be a finite speed (m/s)")
    if not (np.isfinite(sigma) and sigma > 0.0):
        raise EcosystemInputError(f"Stroke Width σ {sigma}: must be a positive length (m)")
    try:
        strokes = sketch.read_flow_strokes(obj, layer.name, context.scene.frame_current)
    except ValueError as err:  # atoll.sketch.SketchError: the layer and the stroke
        raise EcosystemInputError(f"Sketch '{obj.name}': {err}") from err
    if not strokes:
        raise EcosystemInputError(
            f"Sketch '{obj.name}': the layer '{layer.name}' has no strokes: draw the currents on it "
            "(top view, in the water's direction), delete the layer, or turn Current Strokes off"
        )
    out = []
    for index, points in enumerate(strokes):
        xy = np.asarray(points, dtype=np.float64)[:, :2]
        if float(np.ptp(xy, axis=0).max()) == 0.0:
            raise EcosystemInputError(
                f"Sketch '{obj.name}': layer '{layer.name}', stroke {index} has all its points at one place seen "
                "from above: draw currents in top view"
            )
        out.append({"points": xy.tolist(), "speed": speed, "sigma": sigma})
    return out, f"'{obj.name}' layer '{layer.name}'"


# --------------------------------------------------------------------------------------
# The fitness mask
# --------------------------------------------------------------------------------------


def _mask_values(attribute, owner):
    values = np.zeros(len(attribute.data), dtype=np.float32)
    if len(values):
        attribute.data.foreach_get("value", values)
    if not np.isfinite(values).all():
        raise EcosystemInputError(f"Fitness mask '{MASK_ATTRIBUTE}' of '{owner}' has non-finite values")
    low, high = (float(values.min()), float(values.max())) if len(values) else (0.0, 1.0)
    if low < -1e-6 or high > 1.0 + 1e-6:
        raise EcosystemInputError(
            f"Fitness mask '{MASK_ATTRIBUTE}' of '{owner}' has values from {low:g} to {high:g}: keep it within "
            "0 (nothing spawns) and 1 (as without a mask)"
        )
    return np.clip(values, 0.0, 1.0)


def fitness_mask(context, obj, grid):
    """λ on the terrain's grid ((ny, nx) float32 in [0, 1]) from *obj*'s vertex attribute
    ``eco_mask``, or None when it has none. An island's grid takes vertex k as sample k; a mesh
    sampled from above gives each sample the mask of the surface the heights were read from (its
    evaluated triangles; 1 where the vertical misses it). Raises EcosystemInputError for an
    attribute of another type or domain, or values outside [0, 1]."""
    attribute = obj.data.attributes.get(MASK_ATTRIBUTE)
    if attribute is None:
        return None
    if attribute.domain != "POINT" or attribute.data_type != "FLOAT":
        raise EcosystemInputError(
            f"Fitness mask '{MASK_ATTRIBUTE}' of '{obj.name}' is a {attribute.data_type} attribute on the "
            f"{attribute.domain} domain: it must be a FLOAT attribute on the POINT (vertex) domain; "
            "remove it and use Add Fitness Mask"
        )
    values = _mask_values(attribute, obj.name)
    ny, nx = grid.shape
    if grid.kind == "GRID" and len(values) == nx * ny:  # vertex k = j * nx + i is sample (i, j)
        return np.ascontiguousarray(values.reshape(ny, nx), dtype=np.float32)
    evaluated = obj.evaluated_get(context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    try:
        local = exaggeration.true_heights(obj, erosion_build.mesh_positions(mesh))
        triangles = erosion_build.mesh_triangles(mesh)
        attribute = mesh.attributes.get(MASK_ATTRIBUTE)
        if attribute is None or attribute.domain != "POINT" or attribute.data_type != "FLOAT":
            raise EcosystemInputError(
                f"Fitness mask '{MASK_ATTRIBUTE}' of '{obj.name}': its modifiers do not keep the vertex attribute; "
                "apply them or move the mask after them"
            )
        values = _mask_values(attribute, obj.name)
    finally:
        evaluated.to_mesh_clear()
    xy = _world_xy(obj, local)
    flattened = np.column_stack([xy, values.astype(np.float64)])  # the mask as the height: sampled like the heights
    atoll = engine.load()
    sampled = atoll.sample_mesh_heights(flattened, triangles, tuple(grid.origin), tuple(grid.cell_size), (ny, nx))
    sampled = np.where(np.isfinite(sampled), sampled, 1.0)
    return np.ascontiguousarray(np.clip(sampled, 0.0, 1.0), dtype=np.float32)


# --------------------------------------------------------------------------------------
# Events
# --------------------------------------------------------------------------------------


def section_events(events):
    """The section's ``events`` from the sidebar's list (``ui.props.event_values``): each with only
    the keys its kind takes. Raises EcosystemInputError naming the event (1-based, as listed)."""
    out = []
    for index, event in enumerate(events):
        kind = event["kind"]
        if kind not in EVENT_FIELDS:
            raise EcosystemInputError(f"Event {index + 1}: unknown kind '{kind}'")
        label = f"Event {index + 1} ({EVENT_LABELS[kind]})"
        start, end = float(event["start"]), float(event["end"])
        if not (np.isfinite(start) and np.isfinite(end)) or start < 0.0:
            raise EcosystemInputError(f"{label}: Start and End must be times of 0 s or later")
        if end < start:
            raise EcosystemInputError(f"{label}: End {end:g} s comes before Start {start:g} s")
        item = {"kind": kind.lower(), "start": start, "end": end}
        fields = EVENT_FIELDS[kind]
        if "amount" in fields:
            item["amount"] = float(event["amount"])
        if "centre" in fields:
            item["centre"] = [float(v) for v in event["centre"]]
        if "sigma" in fields:
            sigma = float(event["sigma"])
            if not (np.isfinite(sigma) and sigma > 0.0):
                raise EcosystemInputError(f"{label}: Width σ {sigma:g} must be a positive length (m)")
            item["sigma"] = sigma
        if "wind" in fields:
            item["wind"] = [float(v) for v in event["wind"]]
        if not all(np.isfinite(v).all() for v in item.values() if not isinstance(v, str)):
            raise EcosystemInputError(f"{label}: every value must be a finite number")
        out.append(item)
    return out
