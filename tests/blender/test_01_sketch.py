"""New Island Sketch and the grease-pencil <-> plain data layer (addon/sketch.py)."""

import types

import bpy
import numpy as np
import pytest
from gp_tools import drawing, positions, set_positions

from addon import sketch

LAYERS = ("island", "beach", "lagoon", "reef", "abyss", "profile", "wind")


def test_new_sketch_creates_the_grease_pencil_object_and_its_layers(sketch_object, atoll):
    obj = sketch_object
    assert obj.type == "GREASEPENCIL"
    assert bpy.context.view_layer.objects.active == obj
    assert obj.name in bpy.data.collections["Atoll"].objects
    assert tuple(layer.name for layer in obj.data.layers) == LAYERS
    assert tuple(atoll.RING_REGIONS) == LAYERS[:5]

    scene = atoll.default_scene()["island"]
    expected = {ring["region"]: len(ring["points"]) for ring in scene["rings"]}
    expected["profile"] = len(scene["profile"]["points"])
    expected["wind"] = sum(len(stroke["points"]) for stroke in scene["wind"])
    assert sketch.layer_point_counts(obj) == expected

    for name in LAYERS[:5]:
        strokes = drawing(obj, name).strokes
        assert len(strokes) == 1
        assert strokes[0].cyclic
        assert np.all(positions(obj, name)[:, 2] == 0.0), f"{name} ring is not in the XY plane"
    assert len(drawing(obj, "profile").strokes) == 1
    assert np.all(positions(obj, "profile")[:, 1] == 0.0), "profile is not in the XZ plane at y = 0"
    assert len(drawing(obj, "wind").strokes) == len(scene["wind"])


def test_new_sketch_strokes_are_visible(sketch_object):
    obj = sketch_object
    assert len(obj.data.materials) == len(LAYERS)
    assert all(m.is_grease_pencil for m in obj.data.materials)
    colours = {tuple(round(c, 4) for c in m.grease_pencil.color) for m in obj.data.materials}
    assert len(colours) == len(LAYERS), "each layer should have its own colour"
    for index, name in enumerate(LAYERS):
        d = drawing(obj, name)
        radius = np.zeros(d.attributes.domain_size("POINT"), dtype=np.float32)
        d.attributes["radius"].data.foreach_get("value", radius)
        assert np.all(radius > 0.05), f"{name} strokes are too thin to see"
        assert all(stroke.material_index == index for stroke in d.strokes)


def test_profile_is_placed_at_centre_plus_s(sketch_object, atoll):
    scene = atoll.default_scene()
    cx, _ = atoll.sketch.scene_centre(scene)
    sz = np.asarray(scene["island"]["profile"]["points"])
    p = positions(sketch_object, "profile")
    np.testing.assert_allclose(p[:, 0], cx + sz[:, 0], rtol=0, atol=1e-3)
    np.testing.assert_allclose(p[:, 2], sz[:, 1], rtol=0, atol=1e-4)


def test_reading_the_default_sketch_gives_back_the_default_scene(sketch_object, atoll):
    base = atoll.default_scene()
    scene = sketch.scene_from_sketch(sketch_object, {}, base)
    island, ref = scene["island"], base["island"]
    for got, want in zip(island["rings"], ref["rings"], strict=False):
        assert got["region"] == want["region"]
        assert got["closed"] == want["closed"]
        np.testing.assert_allclose(got["points"], want["points"], atol=1e-3)
    np.testing.assert_allclose(island["profile"]["points"], ref["profile"]["points"], atol=1e-3)
    assert len(island["wind"]) == len(ref["wind"])
    for got, want in zip(island["wind"], ref["wind"], strict=False):
        np.testing.assert_allclose(got["points"], want["points"], atol=1e-3)
    if ref["center"] is not None:
        np.testing.assert_allclose(island["center"], ref["center"], atol=1e-3)
    atoll.validate_scene(scene)


def test_reader_uses_world_coordinates(sketch_object):
    obj = sketch_object
    before = sketch.read_sketch(obj)
    obj.location = (100.0, -50.0, 7.0)
    obj.data.layers["beach"].translation = (0.0, 10.0, 0.0)
    bpy.context.view_layer.update()
    after = sketch.read_sketch(obj)
    np.testing.assert_allclose(
        np.subtract(after["rings"][0]["points"], before["rings"][0]["points"]),
        np.broadcast_to([100.0, -50.0], (len(before["rings"][0]["points"]), 2)),
        atol=1e-3,
    )
    np.testing.assert_allclose(
        np.subtract(after["rings"][1]["points"], before["rings"][1]["points"]),
        np.broadcast_to([100.0, -40.0], (len(before["rings"][1]["points"]), 2)),
        atol=1e-3,
    )
    np.testing.assert_allclose(
        np.subtract(after["profile"], before["profile"]), np.broadcast_to([100.0, 7.0], (len(before["profile"]), 2)), atol=1e-3
    )


def test_parameters_override_the_defaults(sketch_object, atoll):
    values = {
        "resolution": 96,
        "size": 0.0,
        "water_level": 1.5,
        "subsidence": 0.5,
        "seed": 7,
        "lagoon_depth": 8.0,
        "smoothness": 0.25,
        "wind_strength": 12.0,
        "wind_width": 33.0,
        "resistance_fore_reef": 0.1,
    }
    scene = sketch.scene_from_sketch(sketch_object, values, atoll.default_scene())
    island = scene["island"]
    assert scene["seed"] == 7
    assert island["grid"]["resolution"] == [96, 96] and island["grid"]["size"] is None
    assert island["water_level"] == 1.5 and island["subsidence"] == 0.5
    assert island["coral"]["lagoon_depth"] == 8.0 and island["coral"]["smoothness"] == 0.25
    assert island["resistance"]["fore_reef"] == 0.1
    assert all(w["strength"] == 12.0 and w["width"] == 33.0 for w in island["wind"])
    sized = atoll.sketch.apply_parameters(scene, {"size": 3000.0})
    assert sized["island"]["grid"]["size"] == [3000.0, 3000.0]


def test_wind_layer_is_optional(sketch_object, atoll):
    obj = sketch_object
    obj.data.layers.remove(obj.data.layers["wind"])
    scene = sketch.scene_from_sketch(obj, {}, atoll.default_scene())
    assert scene["island"]["wind"] == []


def test_polygon_centroid_matches_the_analytic_centre(atoll):
    theta = np.linspace(0.0, 2.0 * np.pi, 50, endpoint=False)
    ellipse = np.column_stack([30.0 + 200.0 * np.cos(theta), -40.0 + 80.0 * np.sin(theta)])
    np.testing.assert_allclose(atoll.sketch.polygon_centroid(ellipse), (30.0, -40.0), atol=1e-9)
    # An L shape, where the vertex mean is not the centroid.
    ell = [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]
    np.testing.assert_allclose(atoll.sketch.polygon_centroid(ell), (5 / 6, 5 / 6), atol=1e-12)


def test_moving_points_is_what_the_reader_sees(sketch_object):
    obj = sketch_object
    p = positions(obj, "lagoon")
    p[:, :2] *= 1.1
    set_positions(obj, "lagoon", p)
    ring = sketch.read_sketch(obj)["rings"][2]
    np.testing.assert_allclose(ring["points"], p[:, :2], atol=1e-3)


# --- Grease Pencil v3 name resolution across Blender versions -----------------------


def test_this_blender_resolves_to_grease_pencil_v3():
    collection = sketch.grease_pencil_collection()
    expected = "grease_pencils_v3" if bpy.app.version < (5, 0, 0) else "grease_pencils"
    assert sketch.grease_pencil_collection_name() == expected
    data = collection.new("probe")
    assert data.bl_rna.identifier in {"GreasePencilv3", "GreasePencil"}
    assert hasattr(data.layers, "new") and hasattr(data, "layer_groups")  # v3, not legacy v2


def test_name_resolution_on_4_5_prefers_v3_over_the_legacy_collection():
    v3, legacy = object(), object()
    fake_45 = types.SimpleNamespace(grease_pencils_v3=v3, grease_pencils=legacy)
    assert sketch.grease_pencil_collection_name(fake_45) == "grease_pencils_v3"
    assert sketch.grease_pencil_collection(fake_45) is v3


def test_name_resolution_on_5_0_uses_grease_pencils():
    v3 = object()
    fake_50 = types.SimpleNamespace(grease_pencils=v3)
    assert sketch.grease_pencil_collection_name(fake_50) == "grease_pencils"
    assert sketch.grease_pencil_collection(fake_50) is v3


def test_name_resolution_without_grease_pencil_v3_explains():
    with pytest.raises(RuntimeError, match="Grease Pencil v3"):
        sketch.grease_pencil_collection(types.SimpleNamespace())


def test_layers_parented_to_an_object_follow_it(sketch_object):
    before = np.asarray(sketch.read_sketch(sketch_object)["rings"][1]["points"])
    empty = bpy.data.objects.new("Handle", None)
    bpy.context.scene.collection.objects.link(empty)
    empty.location = (0.0, 100.0, 0.0)
    layer = sketch_object.data.layers["beach"]
    layer.parent = empty
    bpy.context.view_layer.update()
    after = np.asarray(sketch.read_sketch(sketch_object)["rings"][1]["points"])
    np.testing.assert_allclose(after - before, np.broadcast_to([0.0, 100.0], before.shape), atol=1e-3)


def test_the_frame_shown_is_read_and_an_earlier_frame_falls_back(sketch_object):
    layer = sketch_object.data.layers["island"]
    later = layer.frames.new(10).drawing
    points = positions(sketch_object, "island") * 0.9
    later.add_strokes([len(points)])
    later.attributes["position"].data.foreach_set("vector", points.ravel())
    later.strokes[0].cyclic = True
    at_10 = sketch.read_sketch(sketch_object, frame_number=10)["rings"][0]["points"]
    np.testing.assert_allclose(at_10, points[:, :2], atol=1e-3)
    at_0 = sketch.read_sketch(sketch_object, frame_number=0)["rings"][0]["points"]
    np.testing.assert_allclose(at_0, positions(sketch_object, "island")[:, :2], atol=1e-3)


def _view_spaces():
    return [
        space
        for screen in bpy.data.screens
        for area in screen.areas
        if area.type == "VIEW_3D"
        for space in area.spaces
        if space.type == "VIEW_3D"
    ]


def test_new_sketch_fits_the_viewports_and_the_camera_to_the_island():
    """Blender's 1 000 m viewport clip and 100 m camera clip cut a 5 km sketch off: after New
    Island Sketch every viewport and the scene camera hold ten times its extent, with a near clip
    no more than 10^5 times closer, and the viewports look at its centre from 1.5 extents."""
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    bpy.context.scene.collection.objects.link(camera)
    bpy.context.scene.camera = camera
    camera.data.clip_end = 100.0  # the default startup file's camera
    assert _view_spaces()[0].clip_end == 1000.0
    assert bpy.ops.atoll.new_island_sketch() == {"FINISHED"}
    every = np.concatenate([positions(bpy.data.objects["Atoll Sketch"], name) for name in LAYERS])
    extent = float(max(np.ptp(every[:, 0]), np.ptp(every[:, 1])))
    centre = 0.5 * (every.min(axis=0) + every.max(axis=0))
    assert extent > 4000.0  # the default island is kilometres wide
    spaces = _view_spaces()
    assert spaces
    for space in spaces:
        assert space.clip_end >= 10.0 * extent * (1 - 1e-6)
        assert space.clip_end / space.clip_start <= 1.0e5 * (1 + 1e-6)
        assert space.region_3d.view_distance == pytest.approx(1.5 * extent, rel=1e-5)
        np.testing.assert_allclose(np.array(space.region_3d.view_location), centre, rtol=0, atol=1e-2)
    assert camera.data.clip_end >= 10.0 * extent * (1 - 1e-6)
    assert camera.data.clip_end / camera.data.clip_start <= 1.0e5 * (1 + 1e-6)
