"""The profile's landmarks drawn on the sketch: one short vertical stroke per ring, on the profile
in the sketch's front view, at the ring's mean radius (``atoll.profile_landmarks``), where the
engine reads the profile point that lands on that ring.

The strokes go to their own layer, ``profile_ticks``, locked so that they are not edited by
mistake; the sketch reader takes only the island layers (``atoll.sketch.SKETCH_LAYERS``), so
this layer never changes the island. Importing this module loads no native code.
"""

import numpy as np

from . import engine, sketch

LAYER_NAME = "profile_ticks"
# The ticks are this much wider than the sketch's strokes.
_RADIUS_FACTOR = 1.5


def _reading_frame(obj, frame_number):
    """``(placement 4x4, front-view direction)`` the sketch's strokes are read with, as
    ``addon.sketch.read_sketch`` reads them: the sketch's own views, or the world's when its own
    see it edge-on."""
    rules = sketch.layers()
    placement, direction = rules.sketch_placement(np.array(obj.matrix_world, dtype=np.float64))
    if np.array_equal(placement, np.eye(4)):
        return placement, direction
    try:
        rules.sketch_data(sketch.read_layers(obj, rules.SKETCH_LAYERS, frame_number, placement), direction)
    except rules.EdgeOnSketchError:
        return np.eye(4), [1.0, 0.0]
    except rules.SketchError:
        pass
    return placement, direction


def profile_start(obj, scene, frame_number, placement, direction):
    """(x, y) [m], where the sketch is read (after *placement*), of the profile stroke's end
    nearer the island centre: the point the engine measures the profile from
    (``atoll.sketch.orient_profile``)."""
    rules = sketch.layers()
    strokes = sketch.read_layer_strokes(obj, rules.PROFILE_LAYER, frame_number, placement) or []
    if not strokes or len(strokes[0][0]) == 0:
        raise rules.SketchError(f"Layer '{rules.PROFILE_LAYER}' has no strokes: draw the front-view profile")
    points = strokes[0][0]
    d = np.asarray(direction, dtype=np.float64)
    centre_along = float(np.dot(rules.scene_centre(scene), d))
    first, last = points[0, :2], points[-1, :2]
    return last if abs(float(last @ d) - centre_along) < abs(float(first @ d) - centre_along) else first


def _tick_materials(data, region_colours):
    """Material index of each ring's tick: a material of the ring's colour, its own."""
    rules = sketch.layers()
    colours = sketch._layer_colours(region_colours)
    indices = []
    for name in rules.RING_LAYERS:
        material = sketch._sketch_material(f"Atoll Sketch {LAYER_NAME} {name}", colours[name])
        index = next((k for k, m in enumerate(data.materials) if m == material), None)
        if index is None:
            data.materials.append(material)
            index = len(data.materials) - 1
        indices.append(index)
    return indices


def _ticks_layer(obj, frame_number):
    """The ``profile_ticks`` layer and its drawing at *frame_number*, made when missing (without
    becoming the active layer), locked."""
    data = obj.data
    layer = data.layers.get(LAYER_NAME)
    if layer is None:
        active = data.layers.active
        layer = data.layers.new(LAYER_NAME, set_active=False)
        if active is not None:
            data.layers.active = active
    drawing = sketch._layer_drawing(layer, frame_number)
    if drawing is None:
        drawing = layer.frames.new(frame_number).drawing
    layer.lock = True
    return layer, drawing


def update_profile_ticks(obj, scene, frame_number, region_colours=None):
    """(Re)draw the ``profile_ticks`` layer of the sketch *obj*: one 2-point stroke per ring (in
    RING_LAYERS order, each with a material of its ring's colour) on the profile at the ring's
    mean radius, in the layer's drawing space, for *scene* (the scene dict read from *obj*).
    Everything is computed before the sketch changes: raises ``atoll.sketch.SketchError`` (a
    ValueError) for rings the engine would refuse, a missing profile or a singular transform,
    leaving the sketch as it was. Returns the ticks (``atoll.profile_landmarks.landmark_ticks``,
    in world space)."""
    atoll = engine.get()
    rules = atoll.sketch
    region_colours = atoll.REGION_COLOURS if region_colours is None else region_colours
    placement, direction = _reading_frame(obj, frame_number)
    start = profile_start(obj, scene, frame_number, placement, direction)
    ticks = atoll.profile_landmarks.landmark_ticks(scene, direction, profile_start=start)
    layer = obj.data.layers.get(LAYER_NAME)
    layer_to_world = sketch._layer_to_world(obj, layer) if layer is not None else np.array(obj.matrix_world, dtype=np.float64)
    try:
        to_drawing = np.linalg.inv(placement @ layer_to_world)
    except np.linalg.LinAlgError:
        raise rules.SketchError(
            f"Layer '{LAYER_NAME}': its transform (or the object's) has a zero scale; cannot draw into it"
        ) from None
    strokes = [(t["points"] @ to_drawing[:3, :3].T + to_drawing[:3, 3], False) for t in ticks]
    abyss = np.asarray(scene["island"]["rings"][-1]["points"], dtype=np.float64)
    radius = _RADIUS_FACTOR * 0.0025 * float(max(np.ptp(abyss[:, 0]), np.ptp(abyss[:, 1]), 1.0))

    materials = _tick_materials(obj.data, region_colours)
    _, drawing = _ticks_layer(obj, frame_number)
    sketch.write_layer_strokes(drawing, strokes, radius, 0)
    for index, material_index in enumerate(materials):
        drawing.strokes[index].material_index = material_index
    obj.data.update_tag()
    return ticks


def refresh_if_shown(obj, frame_number):
    """Redraw the ticks of a sketch that shows them (it has the ``profile_ticks`` layer), after
    its rings or profile changed (an island preset, an Island from Sketch run). A sketch that
    cannot be read keeps its old ticks: the next run reports what is wrong with it."""
    if obj is None or not hasattr(obj, "data") or obj.data.layers.get(LAYER_NAME) is None:
        return
    atoll = engine.get()
    try:
        scene = sketch.scene_from_sketch(obj, {}, atoll.default_scene(), frame_number)
        update_profile_ticks(obj, scene, frame_number)
    except ValueError:
        pass
