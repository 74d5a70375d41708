"""Grease-pencil sketch <-> plain strokes.

Everything Blender-version specific about Grease Pencil v3 lives here:
4.3-4.5 keep its data-blocks in ``bpy.data.grease_pencils_v3`` (``grease_pencils``
is the legacy v2 collection there), 5.0 renamed the collection to
``bpy.data.grease_pencils``. The object type is ``'GREASEPENCIL'`` in both.

This module reads a sketch's layers into plain world-space strokes (each layer's drawing
at the scene's current frame, or its first one) and draws strokes back into layers. What
the strokes mean (layer names, reading rules, the scene dict they make) is the engine's
``atoll.sketch``.
"""

import bpy
import numpy as np

from . import engine

SKETCH_NAME = "Atoll Sketch"
OBJECT_TYPE = "GREASEPENCIL"

# Region whose colour a ring layer's strokes take in the viewport.
_RING_COLOUR_REGION = {"island": "island", "beach": "beach", "lagoon": "lagoon", "reef": "reef_crest", "abyss": "abyss"}
_PROFILE_COLOUR = (0.9, 0.3, 0.1)
_WIND_COLOUR = (0.85, 0.9, 1.0)
_CURRENTS_COLOUR = (0.1, 0.55, 0.95)


class SketchError(ValueError):
    """The sketch cannot be read; the message names the object and the problem."""


def layers():
    """The engine's sketch conventions (``atoll.sketch``): layer names and reading rules."""
    return engine.get().sketch


# --------------------------------------------------------------------------------------
# Version-tolerant access to Grease Pencil v3 data
# --------------------------------------------------------------------------------------


def grease_pencil_collection_name(data=None):
    """Name of the ``bpy.data`` collection holding Grease Pencil v3 data-blocks.

    ``'grease_pencils_v3'`` on 4.3-4.5 (where ``grease_pencils`` holds legacy v2 data),
    ``'grease_pencils'`` on 5.0 and later.
    """
    data = bpy.data if data is None else data
    if hasattr(data, "grease_pencils_v3"):
        return "grease_pencils_v3"
    if hasattr(data, "grease_pencils"):
        return "grease_pencils"
    raise RuntimeError("This Blender has no Grease Pencil v3 data (Blender 4.3 or later is needed)")


def grease_pencil_collection(data=None):
    """The ``bpy.data`` collection of Grease Pencil v3 data-blocks for this Blender version."""
    data = bpy.data if data is None else data
    return getattr(data, grease_pencil_collection_name(data))


def is_sketch_candidate(obj):
    """True if *obj* is a Grease Pencil v3 object (whatever its layers)."""
    return obj is not None and obj.type == OBJECT_TYPE


def has_atoll_layers(obj):
    """True if *obj* is a Grease Pencil v3 object with at least the ``island`` layer."""
    return is_sketch_candidate(obj) and obj.data.layers.get(layers().RING_LAYERS[0]) is not None


def find_sketch(context):
    """The sketch to read: the active object if it is an Atoll sketch, else the
    object named "Atoll Sketch" in the scene, else the active grease-pencil
    object (so that reading it explains what is missing), else None."""
    active = context.active_object
    if has_atoll_layers(active):
        return active
    named = context.scene.objects.get(SKETCH_NAME)
    if is_sketch_candidate(named):
        return named
    if is_sketch_candidate(active):
        return active
    return None


def _layer_to_world(obj, layer):
    """4x4 matrix from a layer's drawing space to world space (numpy float64)."""
    parent = getattr(layer, "parent", None)
    if parent is not None:  # as Blender's Layer::to_world_space
        parent_to_world = parent.matrix_world
        bone_name = getattr(layer, "parent_bone", "")
        if bone_name and parent.type == "ARMATURE" and parent.pose is not None:
            bone = parent.pose.bones.get(bone_name)
            if bone is not None:
                parent_to_world = parent_to_world @ bone.matrix
        matrix = parent_to_world @ layer.matrix_parent_inverse @ layer.matrix_local
    else:
        matrix = obj.matrix_world @ layer.matrix_local
    return np.array(matrix, dtype=np.float64)


def _layer_drawing(layer, frame_number):
    """The drawing of *layer* shown at *frame_number*, or its first drawing, or None."""
    frame = layer.get_frame_at(frame_number) if frame_number is not None else None
    if frame is None and len(layer.frames):
        frame = min(layer.frames, key=lambda f: f.frame_number)
    return None if frame is None else frame.drawing


def read_drawing_strokes(drawing):
    """Strokes of a drawing in its own space: a list of ``(points (n, 3) float64, cyclic)``."""
    # An empty drawing reports len(curve_offsets) == 1 but holds no offsets.
    n_strokes = drawing.attributes.domain_size("CURVE")
    if n_strokes <= 0:
        return []
    offsets = np.zeros(n_strokes + 1, dtype=np.int32)
    drawing.curve_offsets.foreach_get("value", offsets)
    positions = drawing.attributes.get("position")
    n_points = int(offsets[-1])
    flat = np.zeros(n_points * 3, dtype=np.float32)
    if positions is not None and n_points:
        positions.data.foreach_get("vector", flat)
    points = flat.reshape(-1, 3).astype(np.float64)
    cyclic = np.zeros(n_strokes, dtype=bool)
    cyclic_attribute = drawing.attributes.get("cyclic")
    if cyclic_attribute is not None:
        cyclic_attribute.data.foreach_get("value", cyclic)
    return [(points[offsets[k] : offsets[k + 1]], bool(cyclic[k])) for k in range(n_strokes)]


def read_layer_strokes(obj, layer_name, frame_number=None, placement=None):
    """World-space strokes of one layer: a list of ``(points (n, 3), cyclic)``, or None if the
    layer is missing; moved by the 4x4 *placement* after the layer's own transform when given
    (``atoll.sketch.sketch_placement``). Raises ``atoll.sketch.SketchError`` for a non-finite
    coordinate."""
    layer = obj.data.layers.get(layer_name)
    if layer is None:
        return None
    drawing = _layer_drawing(layer, frame_number)
    if drawing is None:
        return []
    to_world = _layer_to_world(obj, layer)
    if placement is not None:
        to_world = np.asarray(placement, dtype=np.float64) @ to_world
    return layers().world_strokes(layer_name, read_drawing_strokes(drawing), to_world)


def read_layers(obj, names, frame_number=None, placement=None):
    """``{layer name: world-space strokes}`` of the layers *names* that *obj* has."""
    strokes = {name: read_layer_strokes(obj, name, frame_number, placement) for name in names}
    return {name: value for name, value in strokes.items() if value is not None}


def sketch_bounds(obj, frame_number=None):
    """World bounds ``(low, high)`` (x, y, z) [m] of every point of every layer of a sketch; the
    origin's point for a sketch without any."""
    strokes = read_layers(obj, [layer.name for layer in obj.data.layers], frame_number)
    points = [p for layer in strokes.values() for p, _ in layer if len(p)]
    if not points:
        origin = tuple(obj.matrix_world.translation)
        return origin, origin
    every = np.concatenate(points)
    return tuple(float(v) for v in every.min(axis=0)), tuple(float(v) for v in every.max(axis=0))


def read_sketch(obj, frame_number=None):
    """The island an Atoll sketch draws, as plain data (``atoll.sketch.sketch_data``, with each
    wind stroke's own strength and width in ``wind_parameters``). Raises SketchError (a
    ValueError) naming the problem."""
    data = _read_sketch_data(obj, frame_number)
    data["wind_parameters"] = read_wind_parameters(obj, frame_number)
    return data


def _read_sketch_data(obj, frame_number):
    if not is_sketch_candidate(obj):
        raise SketchError(
            f"'{getattr(obj, 'name', obj)}' is not a grease-pencil object; "
            "select the Atoll Sketch or create one with New Island Sketch"
        )
    rules = layers()
    to_world = np.array(obj.matrix_world, dtype=np.float64)
    placement, direction = rules.sketch_placement(to_world)
    try:  # in the sketch's own top and front views, whatever its rotation
        return rules.sketch_data(read_layers(obj, rules.SKETCH_LAYERS, frame_number, placement), direction)
    except rules.EdgeOnSketchError as edge_on:
        if np.array_equal(placement, np.eye(4)):
            raise
        # Strokes drawn after the object was turned lie in the world's views: read them there.
        try:
            return rules.sketch_data(read_layers(obj, rules.SKETCH_LAYERS, frame_number))
        except rules.SketchError:
            raise rules.EdgeOnSketchError(
                f"{edge_on} (the sketch object is {rules.describe_rotation(to_world)}; "
                "neither its own views nor the world's show the sketch)"
            ) from None


# --------------------------------------------------------------------------------------
# Per-stroke wind: a wind stroke's own strength and width, as stroke (CURVE) attributes
# --------------------------------------------------------------------------------------

#: Stroke attributes of the wind layer: whether the stroke has its own values (strokes drawn
#: later get False: they take the sidebar's), its strength [m] and its width sigma [m].
WIND_OWN, WIND_STRENGTH, WIND_WIDTH = "atoll_wind_own", "atoll_wind_strength", "atoll_wind_width"


def _curve_values(drawing, name, dtype):
    attribute = drawing.attributes.get(name)
    n = drawing.attributes.domain_size("CURVE")
    if attribute is None or attribute.domain != "CURVE" or n <= 0:
        return None
    values = np.zeros(n, dtype=dtype)
    attribute.data.foreach_get("value", values)
    return values


def wind_drawing(obj, frame_number=None):
    """The wind layer's drawing shown at *frame_number*, or None."""
    layer = obj.data.layers.get(layers().WIND_LAYER)
    return None if layer is None else _layer_drawing(layer, frame_number)


def read_wind_parameters(obj, frame_number=None):
    """Per wind stroke, in drawing order: ``{"strength", "width"}`` [m] for a stroke with its own
    values, None for one that takes the sidebar's."""
    drawing = wind_drawing(obj, frame_number)
    if drawing is None:
        return []
    n = drawing.attributes.domain_size("CURVE")
    own = _curve_values(drawing, WIND_OWN, bool)
    strength = _curve_values(drawing, WIND_STRENGTH, np.float32)
    width = _curve_values(drawing, WIND_WIDTH, np.float32)
    if own is None or strength is None or width is None:
        return [None] * max(n, 0)
    return [{"strength": float(strength[k]), "width": float(width[k])} if own[k] else None for k in range(n)]


def write_wind_parameters(drawing, parameters):
    """Set the wind strokes' own values: *parameters* is ``{stroke index: {"strength", "width"}
    or None}`` (None: the stroke takes the sidebar's values again). Raises SketchError, before
    any change, for a stroke index the drawing does not have or a value out of range."""
    n = drawing.attributes.domain_size("CURVE")
    for index, values in parameters.items():
        if not 0 <= index < n:
            raise layers().SketchError(f"Layer 'wind' has {n} strokes: there is no stroke {index}")
        if values is not None and not (values["strength"] >= 0.0 and values["width"] >= 1.0):
            raise layers().SketchError(f"Layer 'wind', stroke {index}: the strength must be ≥ 0 m and the width ≥ 1 m")
    kinds = ((WIND_OWN, "BOOLEAN", bool), (WIND_STRENGTH, "FLOAT", np.float32), (WIND_WIDTH, "FLOAT", np.float32))
    for name, kind, _ in kinds:  # all made first: adding an attribute invalidates the others' references
        attribute = drawing.attributes.get(name)
        if attribute is not None and (attribute.domain != "CURVE" or attribute.data_type != kind):
            drawing.attributes.remove(attribute)
            attribute = None
        if attribute is None:
            drawing.attributes.new(name, kind, "CURVE")
    for name, _, dtype in kinds:
        values = np.zeros(n, dtype=dtype)
        drawing.attributes[name].data.foreach_get("value", values)
        for index, own in parameters.items():
            if name == WIND_OWN:
                values[index] = own is not None
            elif own is not None:
                values[index] = own["strength"] if name == WIND_STRENGTH else own["width"]
        drawing.attributes[name].data.foreach_set("value", values)


def scene_from_sketch(obj, values, base_scene, frame_number=None):
    """Read *obj* and build the scene dict the engine takes (``atoll.sketch.scene_from_sketch``)."""
    return layers().scene_from_sketch(read_sketch(obj, frame_number), values, base_scene)


# --------------------------------------------------------------------------------------
# Creating the default sketch
# --------------------------------------------------------------------------------------


def _sketch_material(name, colour):
    material = bpy.data.materials.get(name)
    if material is None or not material.is_grease_pencil:
        material = bpy.data.materials.new(name)
        bpy.data.materials.create_gpencil_data(material)
    material.grease_pencil.color = (*colour[:3], 1.0)
    material.grease_pencil.show_fill = False
    return material


def write_layer_strokes(drawing, strokes, radius, material_index):
    """Replace a drawing's strokes with *strokes* (list of ``(points (n, 3), cyclic)``)."""
    if drawing.attributes.domain_size("CURVE") > 0:
        drawing.remove_strokes()
    if not strokes:
        return
    drawing.add_strokes([len(points) for points, _ in strokes])
    positions = np.concatenate([points for points, _ in strokes]).astype(np.float32)
    drawing.attributes["position"].data.foreach_set("vector", positions.ravel())
    for index, (_, cyclic) in enumerate(strokes):
        stroke = drawing.strokes[index]
        stroke.cyclic = cyclic
        stroke.material_index = material_index
    radii = drawing.attributes.get("radius") or drawing.attributes.new("radius", "FLOAT", "POINT")
    radii.data.foreach_set("value", np.full(len(positions), radius, dtype=np.float32))
    drawing.tag_positions_changed()


def _stroke_radius(strokes):
    abyss = np.asarray(strokes[layers().RING_LAYERS[-1]][0][0])
    return 0.0025 * float(max(np.ptp(abyss[:, 0]), np.ptp(abyss[:, 1]), 1.0))


def _layer_colours(region_colours):
    rules = layers()
    colours = {layer: region_colours.get(_RING_COLOUR_REGION[layer], (0.5, 0.5, 0.5)) for layer in rules.RING_LAYERS}
    colours[rules.PROFILE_LAYER] = _PROFILE_COLOUR
    colours[rules.WIND_LAYER] = _WIND_COLOUR
    return colours


def _ensure_sketch_layer(data, layer_name, colour, frame_number):
    """The drawing of *layer_name* shown at *frame_number*, the layer (with its stroke material)
    and its frame made when missing; returns ``(drawing, material index)``."""
    material = _sketch_material(f"Atoll Sketch {layer_name}", colour)
    index = next((k for k, m in enumerate(data.materials) if m == material), None)
    if index is None:
        data.materials.append(material)
        index = len(data.materials) - 1
    layer = data.layers.get(layer_name) or data.layers.new(layer_name)
    drawing = _layer_drawing(layer, frame_number)
    if drawing is None:
        drawing = layer.frames.new(frame_number).drawing
    return drawing, index


def create_sketch(scene, region_colours, collection, name=SKETCH_NAME, frame_number=1):
    """Create a grease-pencil object drawing *scene* (a scene dict) and link it to *collection*.

    One layer per ring (a closed stroke in the XY plane), a ``profile`` layer (one
    stroke in the XZ plane at y = 0, x = centre.x + s) and a ``wind`` layer.
    """
    rules = layers()
    strokes = rules.sketch_strokes(scene)
    radius = _stroke_radius(strokes)
    data = grease_pencil_collection().new(name)
    obj = bpy.data.objects.new(name, data)
    collection.objects.link(obj)
    colours = _layer_colours(region_colours)
    for layer_name in rules.SKETCH_LAYERS:
        drawing, index = _ensure_sketch_layer(data, layer_name, colours[layer_name], frame_number)
        write_layer_strokes(drawing, strokes.get(layer_name, []), radius, index)
    data.layers.active = data.layers[rules.RING_LAYERS[0]]
    return obj


def write_sketch(obj, scene, region_colours, frame_number):
    """Redraw every island layer of the sketch *obj* with *scene*'s strokes, in the sketch's own
    space: the scene's point (x, y, z) lands where the object places its local point (x, y, z)
    (``read_sketch_local`` gives it back). Layers missing from the sketch are added; the
    drawings shown at *frame_number* are replaced. Raises SketchError, before any change, when
    the object or a layer transform is singular."""
    rules = layers()
    strokes = rules.sketch_strokes(scene)
    object_to_world = np.array(obj.matrix_world, dtype=np.float64)
    to_drawing = {}
    for layer_name in rules.SKETCH_LAYERS:
        layer = obj.data.layers.get(layer_name)
        layer_to_world = _layer_to_world(obj, layer) if layer is not None else object_to_world
        try:
            to_drawing[layer_name] = np.linalg.inv(layer_to_world) @ object_to_world
        except np.linalg.LinAlgError:
            raise rules.SketchError(
                f"Layer '{layer_name}': its transform (or the object's) has a zero scale; cannot draw into it"
            ) from None
    radius = _stroke_radius(strokes)
    colours = _layer_colours(region_colours)
    for layer_name in rules.SKETCH_LAYERS:
        drawing, index = _ensure_sketch_layer(obj.data, layer_name, colours[layer_name], frame_number)
        matrix = to_drawing[layer_name]
        moved = [(points @ matrix[:3, :3].T + matrix[:3, 3], cyclic) for points, cyclic in strokes.get(layer_name, [])]
        write_layer_strokes(drawing, moved, radius, index)
        if layer_name == rules.WIND_LAYER and moved:
            write_wind_parameters(drawing, _own_wind(scene["island"].get("wind") or []))


def _own_wind(wind):
    """``{stroke: values}`` for write_wind_parameters: a stroke whose strength or width differs
    from the first stroke's (which the sidebar takes) keeps its own."""
    first = wind[0]
    own = {}
    for index, stroke in enumerate(wind):
        values = {"strength": float(stroke.get("strength", 0.0)), "width": float(stroke.get("width", 1.0))}
        same = values["strength"] == first.get("strength") and values["width"] == first.get("width")
        own[index] = None if same else values
    return own


def read_sketch_local(obj, frame_number=None):
    """The island *obj* draws, as ``read_sketch`` gives it but in the object's own space
    (its location, rotation and scale left out; the layers' own transforms kept)."""
    rules = layers()
    try:
        to_local = np.linalg.inv(np.array(obj.matrix_world, dtype=np.float64))
    except np.linalg.LinAlgError:
        raise rules.SketchError(f"'{obj.name}' has a zero scale") from None
    data = rules.sketch_data(read_layers(obj, rules.SKETCH_LAYERS, frame_number, to_local))
    data["wind_parameters"] = read_wind_parameters(obj, frame_number)
    return data


def layer_point_counts(obj):
    """Number of points in each layer's drawing, by layer name (for tests and the UI)."""
    counts = {}
    for layer in obj.data.layers:
        drawing = _layer_drawing(layer, None)
        counts[layer.name] = 0 if drawing is None else sum(len(p) for p, _ in read_drawing_strokes(drawing))
    return counts


# --------------------------------------------------------------------------------------
# Flow strokes (erosion): wind and currents as 3D world-space polylines
# --------------------------------------------------------------------------------------


def find_flow_sketch(context):
    """The grease-pencil object whose ``wind``/``currents`` layers guide erosion: the object
    named "Atoll Sketch", else the first grease-pencil object of the scene with one of those
    layers, else None."""
    named = context.scene.objects.get(SKETCH_NAME)
    if is_sketch_candidate(named):
        return named
    flow_layers = layers().FLOW_LAYERS
    for obj in context.scene.objects:
        if is_sketch_candidate(obj) and any(obj.data.layers.get(name) is not None for name in flow_layers):
            return obj
    return None


def read_flow_strokes(obj, layer_name, frame_number=None):
    """Every stroke of a flow layer as a world-space (n, 3) polyline (``atoll.sketch.flow_strokes``);
    [] if the layer is missing or empty."""
    return layers().flow_strokes(layer_name, read_layer_strokes(obj, layer_name, frame_number) or [])


def ensure_flow_layer(obj, layer_name, frame_number=1):
    """The layer *layer_name* of sketch *obj*, created (empty, with its own colour) if missing."""
    layer = obj.data.layers.get(layer_name)
    if layer is not None:
        return layer
    colour = _CURRENTS_COLOUR if layer_name == layers().CURRENTS_LAYER else _WIND_COLOUR
    material = _sketch_material(f"Atoll Sketch {layer_name}", colour)
    if obj.data.materials.find(material.name) < 0:
        obj.data.materials.append(material)
    active = obj.data.layers.active
    layer = obj.data.layers.new(layer_name)
    layer.frames.new(frame_number)
    if active is not None:
        obj.data.layers.active = active
    return layer
