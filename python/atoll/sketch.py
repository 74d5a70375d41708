"""Sketches as plain data: an artist's strokes, layer by layer, into the scene dict the engine
takes, and a scene back into the strokes that draw it. Nothing here loads the native engine.

A sketch is a dict ``{layer name: [(points (n, 3) world [m], closed), ...]}`` (docs/scene-file.md):

* ring layers ``island``, ``beach``, ``lagoon``, ``reef``, ``abyss``: the first stroke, world XY,
  ``closed`` becomes the ring's ``closed``;
* ``profile``: the first stroke, its position along the sketch's front-view direction (world X
  for a sketch that is not turned) becomes the profile coordinate ``s`` and world Z the height
  ``z``, starting from the end nearer the island centre (the engine measures the profile from its
  first point);

The addon reads an island sketch through ``sketch_placement``: whatever the sketch object's
rotation, rings are read in its own top view and the profile in its own front view; only its turn
about the vertical turns the island.
* ``wind``: every stroke, world XY (the layer may be missing or empty: no wind);
* the flow layers of erosion, ``wind`` (air) and ``currents`` (water): every stroke, as a 3D
  polyline from its first point to its last.

The island centre is left to the scene (null: the engine takes the area centroid of the
``island`` ring, as ``polygon_centroid`` does).
"""

import copy
import re

import numpy as np

#: Ring layers, centre outwards: each stroke is the outer boundary of one band (atoll.RING_REGIONS).
RING_LAYERS = ("island", "beach", "lagoon", "reef", "abyss")
PROFILE_LAYER = "profile"
WIND_LAYER = "wind"
#: The layers of an island sketch.
SKETCH_LAYERS = RING_LAYERS + (PROFILE_LAYER, WIND_LAYER)
#: Water currents for erosion (optional; an island sketch need not have it).
CURRENTS_LAYER = "currents"
#: Layers whose strokes guide the air (wind) and the water (currents) of an erosion.
FLOW_LAYERS = (WIND_LAYER, CURRENTS_LAYER)


class SketchError(ValueError):
    """The sketch cannot be turned into a scene; the message names the layer and the problem."""


def _points(count):
    return f"{count} point{'' if count == 1 else 's'}"


def world_strokes(layer, strokes, to_world):
    """Strokes ``[(points (n, 3) in a layer's own space, closed), ...]`` moved into world space
    by the 4x4 matrix *to_world*. Raises SketchError naming the layer and the stroke when a
    point is not finite, before or after the transform."""
    matrix = np.asarray(to_world, dtype=np.float64)
    out = []
    for index, (local, closed) in enumerate(strokes):
        local = np.asarray(local, dtype=np.float64).reshape(-1, 3)
        if not np.isfinite(local).all():
            bad = int(np.argwhere(~np.isfinite(local).all(axis=1))[0, 0])
            raise SketchError(f"Layer '{layer}': stroke {index} has a non-finite coordinate at point {bad}")
        world = local @ matrix[:3, :3].T + matrix[:3, 3]
        if not np.isfinite(world).all():
            raise SketchError(
                f"Layer '{layer}': stroke {index} has a non-finite world coordinate " "(check the object and layer transforms)"
            )
        out.append((world, bool(closed)))
    return out


class EdgeOnSketchError(SketchError):
    """The rings or the profile are seen edge-on in the plane they are read in."""


def sketch_placement(object_to_world):
    """The 4x4 matrix that takes an island sketch's world points to where Atoll reads them.

    The rings are read in the sketch's own top view and the profile in its own front view,
    whatever the sketch object's rotation: its tilt about X and Y is undone about the object's
    origin, and only its heading (the turn of its X axis about the vertical) is kept, so that
    turning the sketch about Z turns the island. Location, scale and the layers' own transforms
    stay as they are. Returns ``(placement 4x4, front-view direction [dx, dy])``, the direction
    being the sketch's X axis once placed (the identity and world X for an object that is not
    rotated; the identity alone for one only turned about Z), for ``sketch_data``'s *profile_direction*.
    """
    matrix = np.asarray(object_to_world, dtype=np.float64).reshape(4, 4)
    linear, origin = matrix[:3, :3], matrix[:3, 3]
    u, _, vt = np.linalg.svd(linear)
    if np.linalg.det(u @ vt) < 0.0:  # a mirrored object: keep the mirror in the scale
        u[:, 2] = -u[:, 2]
    rotation = u @ vt
    heading = _heading(rotation)
    c, s = np.cos(heading), np.sin(heading)
    turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    correction = turn @ rotation.T
    if np.allclose(correction, np.eye(3), rtol=0.0, atol=1e-12):
        return np.eye(4), [float(c), float(s)]
    placement = np.eye(4)
    placement[:3, :3] = correction
    placement[:3, 3] = origin - correction @ origin
    return placement, [float(c), float(s)]


def _heading(rotation):
    """Angle [rad] about world Z of a rotation's X axis (of its Y axis, less 90 degrees, when
    the X axis points nearly straight up or down)."""
    x_axis, y_axis = rotation[:, 0], rotation[:, 1]
    if np.hypot(x_axis[0], x_axis[1]) > 0.1:
        return float(np.arctan2(x_axis[1], x_axis[0]))
    return float(np.arctan2(y_axis[1], y_axis[0]) - np.pi / 2.0)


def describe_rotation(object_to_world):
    """The rotation of an object, in words: "rotated 90° about X and 30° about Z" (XYZ Euler
    angles of its world matrix, whole degrees), or "not rotated"."""
    matrix = np.asarray(object_to_world, dtype=np.float64).reshape(4, 4)
    u, _, vt = np.linalg.svd(matrix[:3, :3])
    r = u @ vt
    if np.linalg.det(r) < 0.0:
        r = -r
    # XYZ Euler (R = Rz @ Ry @ Rx), as Blender's rotation_euler in its default mode.
    y = np.arcsin(-np.clip(r[2, 0], -1.0, 1.0))
    if abs(r[2, 0]) < 1.0 - 1e-9:
        x, z = np.arctan2(r[2, 1], r[2, 2]), np.arctan2(r[1, 0], r[0, 0])
    else:
        x, z = np.arctan2(-r[1, 2], r[1, 1]), 0.0
    turns = [
        f"{round(np.degrees(a)):g}° about {axis}" for a, axis in zip((x, y, z), "XYZ", strict=True) if round(np.degrees(a)) % 360
    ]
    if not turns:
        return "not rotated"
    return "rotated " + (turns[0] if len(turns) == 1 else ", ".join(turns[:-1]) + " and " + turns[-1])


def _first_stroke(layers, name, min_points, what):
    if name not in layers:
        raise SketchError(f"Layer '{name}' is missing (an Atoll sketch needs the layers {', '.join(SKETCH_LAYERS)})")
    strokes = layers[name]
    if not strokes:
        raise SketchError(f"Layer '{name}' has no strokes: draw {what}")
    points, closed = strokes[0]
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(points) == 0:
        raise SketchError(f"Layer '{name}': its stroke has no points: draw {what}")
    if len(points) < min_points:
        raise SketchError(f"Layer '{name}': its stroke has {_points(len(points))}, {what} needs at least {min_points}")
    return points, bool(closed)


#: A ring is edge-on when it encloses less than this share of the square of its extent; a
#: profile when its horizontal extent is less than this share of the rings' extent.
EDGE_ON_RING_AREA = 1e-4
EDGE_ON_PROFILE_SPAN = 1e-3


def _ring_edge_on(name, points_xy):
    extent = float(np.ptp(points_xy, axis=0).max())
    x, y = points_xy[:, 0], points_xy[:, 1]
    area = abs(float((x * np.roll(y, -1) - np.roll(x, -1) * y).sum())) / 2.0
    if extent == 0.0:
        return f"Layer '{name}': the ring has all its points at one place in the top view"
    if area < EDGE_ON_RING_AREA * extent * extent:
        return (
            f"Layer '{name}': the ring is seen edge-on in the top view: it encloses {area:.3g} m² "
            f"across {extent:.4g} m; draw the rings in the Top view (the sketch's X-Y plane)"
        )
    return None


def sketch_data(layers, profile_direction=(1.0, 0.0)):
    """The island a sketch draws, as plain lists (world coordinates, metres):
    ``{"rings": [{"region", "points": [[x, y], ...], "closed"}, ...] (RING_LAYERS order),
    "profile": [[t, z], ...], "profile_direction": [dx, dy], "wind": [[[x, y], ...], ...]}``.

    The rings and the wind are read from the top (world X, Y); the profile in the vertical plane
    along *profile_direction* (a horizontal unit vector, world X by default): ``t`` is a point's
    position along it and ``z`` its height. Raises SketchError; EdgeOnSketchError when a ring or
    the profile is seen edge-on, nearly flat for its size."""
    rings = []
    for name in RING_LAYERS:
        points, closed = _first_stroke(layers, name, 3, f"a closed '{name}' ring")
        problem = _ring_edge_on(name, points[:, :2])
        if problem:
            raise EdgeOnSketchError(problem)
        rings.append({"region": name, "points": points[:, :2].tolist(), "closed": closed})
    profile, _ = _first_stroke(layers, PROFILE_LAYER, 2, "the front-view profile")
    direction = np.asarray(profile_direction, dtype=np.float64)[:2]
    direction = direction / np.linalg.norm(direction)
    along = profile[:, :2] @ direction
    ring_extent = max(float(np.ptp(np.asarray(r["points"]), axis=0).max()) for r in rings)
    span = float(np.ptp(along))
    if span < EDGE_ON_PROFILE_SPAN * ring_extent:
        raise EdgeOnSketchError(
            f"Layer '{PROFILE_LAYER}': the profile is seen edge-on in the front view: it spans {span:.3g} m "
            f"across against rings {ring_extent:.4g} m across; draw it in the Front view (the sketch's X-Z plane)"
        )
    wind = []
    for index, (points, _) in enumerate(layers.get(WIND_LAYER, [])):
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if len(points) < 2:
            raise SketchError(f"Layer '{WIND_LAYER}': stroke {index} has {_points(len(points))}, a wind stroke needs at least 2")
        wind.append(points[:, :2].tolist())
    return {
        "rings": rings,
        "profile": np.column_stack([along, profile[:, 2]]).tolist(),
        "profile_direction": direction.tolist(),
        "wind": wind,
    }


def flow_strokes(layer, strokes):
    """Every stroke of a flow layer as a world-space (n, 3) float64 polyline, in drawing order.
    Raises SketchError for a stroke of fewer than 2 points or with all its points at one place."""
    out = []
    for index, (points, _) in enumerate(strokes):
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if len(points) < 2:
            raise SketchError(f"Layer '{layer}': stroke {index} has {_points(len(points))}, a flow stroke needs at least 2")
        if float(np.ptp(points, axis=0).max()) == 0.0:
            raise SketchError(f"Layer '{layer}': stroke {index} has all its points at one place")
        out.append(points)
    return out


def polygon_centroid(points_xy):
    """Area centroid of a closed polygon (n, 2); the vertex mean if its area is ~0."""
    p = np.asarray(points_xy, dtype=np.float64)
    x, y = p[:, 0], p[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = cross.sum() / 2.0
    scale = max(float(np.ptp(x)), float(np.ptp(y)), 1e-12)
    if abs(area) <= 1e-9 * scale * scale:
        return float(x.mean()), float(y.mean())
    cx = ((x + xn) * cross).sum() / (6.0 * area)
    cy = ((y + yn) * cross).sum() / (6.0 * area)
    return float(cx), float(cy)


_CORAL_KEYS = ("lagoon_depth", "back_reef_depth", "crest_depth", "photic_depth", "crest_start", "smoothness")
_RESISTANCE_KEYS = ("island", "beach", "lagoon", "reef", "fore_reef", "abyss")


def apply_parameters(scene, values):
    """Write flat parameter values (``seed``, ``water_level``, ``resolution``, ``size`` [m; 0: fit],
    ``use_corals``, the coral depths, ``resistance_<band>``, ``wind_width``, ``wind_strength``)
    into a scene dict, in place; returns it."""
    island = scene["island"]
    if "seed" in values:
        scene["seed"] = int(values["seed"])
    for key in ("water_level", "subsidence"):
        if key in values:
            island[key] = float(values[key])
    coral = island.setdefault("coral", {})
    for key in _CORAL_KEYS:
        if key in values:
            coral[key] = float(values[key])
    if "use_corals" in values:
        coral["enabled"] = bool(values["use_corals"])
    resistance = island.setdefault("resistance", {})
    for key in _RESISTANCE_KEYS:
        if f"resistance_{key}" in values:
            resistance[key] = float(values[f"resistance_{key}"])
    grid = island.setdefault("grid", {"resolution": [256, 256], "size": None, "center": None})
    if "resolution" in values:
        grid["resolution"] = [int(values["resolution"]), int(values["resolution"])]
    if "size" in values:
        size = float(values["size"])
        grid["size"] = None if size <= 0.0 else [size, size]
    for stroke in island.get("wind", []):
        if "wind_width" in values:
            stroke["width"] = float(values["wind_width"])
        if "wind_strength" in values:
            stroke["strength"] = float(values["wind_strength"])
    return scene


def scene_parameters(scene, grid=True):
    """The flat parameter values of a scene dict (the inverse of ``apply_parameters``): only the
    keys the scene holds; with *grid* False, not ``resolution`` and ``size``."""
    values = {}
    island = scene["island"]
    if "seed" in scene:
        values["seed"] = int(scene["seed"])
    for key in ("water_level", "subsidence"):
        if key in island:
            values[key] = float(island[key])
    for key, value in island.get("coral", {}).items():
        if key == "enabled":
            values["use_corals"] = bool(value)
        elif key in _CORAL_KEYS:
            values[key] = float(value)
    for key, value in island.get("resistance", {}).items():
        if key in _RESISTANCE_KEYS:
            values[f"resistance_{key}"] = float(value)
    wind = island.get("wind") or []
    if wind:
        for key, name in (("strength", "wind_strength"), ("width", "wind_width")):
            if key in wind[0]:
                values[name] = float(wind[0][key])
    layout = island.get("grid", {}) if grid else {}
    if layout.get("resolution"):
        resolution = layout["resolution"]
        values["resolution"] = int(resolution[0] if isinstance(resolution, list | tuple) else resolution)
    if layout.get("size"):
        size = layout["size"]
        values["size"] = float(size[0] if isinstance(size, list | tuple) else size)
    return values


def orient_profile(profile_xz, centre_x):
    """The profile as ``[[s, z], ...]`` starting at the end drawn nearer the island centre.

    *profile_xz* is ``[[t, z], ...]`` with ``t`` the position along the profile's direction, and
    *centre_x* the centre's position along it. ``s = x - x_start``: the engine measures the
    profile from its first point (the centre) outwards, in either direction; a stroke drawn from
    the abyss inwards is reversed here so that it still starts at the centre.
    """
    p = np.asarray(profile_xz, dtype=np.float64)
    if abs(p[-1, 0] - centre_x) < abs(p[0, 0] - centre_x):
        p = p[::-1]
    return [[float(x - p[0, 0]), float(z)] for x, z in p]


def scene_from_sketch(data, values, base_scene):
    """Scene dict from ``sketch_data``, flat parameter values and a base scene (the engine's
    ``atoll.default_scene()``); the island centre stays what the base scene says. A wind stroke
    with its own values (``data["wind_parameters"][k]``: ``{"strength", "width"}`` or None) keeps
    them; the others take ``wind_strength`` and ``wind_width``."""
    scene = copy.deepcopy(base_scene)
    island = scene["island"]
    island["rings"] = copy.deepcopy(data["rings"])
    centre = island["center"] if island.get("center") is not None else polygon_centroid(data["rings"][0]["points"])
    direction = data.get("profile_direction", (1.0, 0.0))
    centre_along = float(centre[0]) * direction[0] + float(centre[1]) * direction[1]
    island["profile"] = {"points": orient_profile(data["profile"], centre_along)}
    default_wind = (base_scene["island"].get("wind") or [{}])[0]
    island["wind"] = [
        {
            "points": copy.deepcopy(points),
            "width": float(default_wind.get("width", 100.0)),
            "strength": float(default_wind.get("strength", 10.0)),
        }
        for points in data["wind"]
    ]
    apply_parameters(scene, values)
    # A stroke's own strength and width win over the flat values (which are every other stroke's).
    for stroke, own in zip(island["wind"], data.get("wind_parameters") or [], strict=False):
        if own:
            stroke["strength"], stroke["width"] = float(own["strength"]), float(own["width"])
    return scene


_RING_PATH = re.compile(r"^island\.rings\[(\d+)\](?: \('(\w+)'\))?(.*)$")
_PROFILE_PATH = re.compile(r"^island\.profile(.*)$")
_WIND_PATH = re.compile(r"^island\.wind\[(\d+)\](.*)$")


def explain_scene_error(error):
    """The message of an engine error about a sketched field, naming the layer that drew it.

    Reads the error's ``path`` (the JSON path, a SceneError attribute), never its text: a ring at
    ``island.rings[3] ('reef')`` gives ``Layer 'reef' (island.rings[3]): <detail>``; rings are
    written in RING_LAYERS order, so the index names the layer even without the quoted region.
    Errors about other fields, or without a path, give their message unchanged.
    """
    path, detail = getattr(error, "path", None), getattr(error, "detail", None)
    if not path or detail is None:
        return str(error)
    match = _RING_PATH.match(path)
    if match:
        index = int(match.group(1))
        layer = match.group(2) or (RING_LAYERS[index] if index < len(RING_LAYERS) else None)
        if layer:
            return f"Layer '{layer}' (island.rings[{index}]{match.group(3)}): {detail}"
    match = _PROFILE_PATH.match(path)
    if match:
        return f"Layer '{PROFILE_LAYER}' (island.profile{match.group(1)}): {detail}"
    match = _WIND_PATH.match(path)
    if match:
        return f"Layer '{WIND_LAYER}', stroke {match.group(1)} (island.wind[{match.group(1)}]{match.group(2)}): {detail}"
    return str(error)


def scene_centre(scene):
    """Island centre of a scene dict: its ``center``, or the centroid of its island ring."""
    island = scene["island"]
    if island.get("center") is not None:
        return float(island["center"][0]), float(island["center"][1])
    return polygon_centroid(island["rings"][0]["points"])


def sketch_strokes(scene):
    """Per layer, the strokes ``[(points (n, 3) world, closed), ...]`` that draw *scene*: each ring
    in the XY plane, the profile in the XZ plane at y = 0 (x = centre.x + s), the wind in XY."""
    island = scene["island"]
    cx, _ = scene_centre(scene)
    layers = {}
    for ring in island["rings"]:
        xy = np.asarray(ring["points"], dtype=np.float64).reshape(-1, 2)
        layers[ring["region"]] = [(np.column_stack([xy, np.zeros(len(xy))]), bool(ring.get("closed", True)))]
    sz = np.asarray(island["profile"]["points"], dtype=np.float64).reshape(-1, 2)
    layers[PROFILE_LAYER] = [(np.column_stack([cx + sz[:, 0], np.zeros(len(sz)), sz[:, 1]]), False)]
    layers[WIND_LAYER] = []
    for stroke in island.get("wind", []):
        xy = np.asarray(stroke["points"], dtype=np.float64).reshape(-1, 2)
        layers[WIND_LAYER].append((np.column_stack([xy, np.zeros(len(xy))]), False))
    return layers
