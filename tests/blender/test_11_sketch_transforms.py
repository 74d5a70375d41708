"""Sketches read as the artist drew them: the rings in the sketch's top view and the profile in its
front view, whatever the sketch object's rotation; nearly flat sketches refused with a reason."""

import math

import bpy
import numpy as np
import pytest
from gp_tools import positions, set_positions, snapshot

from addon import sketch


def _rings(data):
    return [np.asarray(ring["points"]) for ring in data["rings"]]


def _island_scene(obj, atoll, resolution=64):
    return sketch.scene_from_sketch(obj, {"resolution": resolution}, atoll.default_scene())


def _turn(points_xy, degrees, about=(0.0, 0.0)):
    a = math.radians(degrees)
    rotation = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    return (np.asarray(points_xy) - about) @ rotation.T + about


@pytest.mark.parametrize("rotation", [(90.0, 0.0, 0.0), (0.0, 90.0, 0.0), (35.0, -20.0, 0.0)])
def test_a_tilted_sketch_is_read_in_its_own_views(sketch_object, atoll, rotation):
    before = _island_scene(sketch_object, atoll)
    sketch_object.rotation_euler = [math.radians(a) for a in rotation]
    bpy.context.view_layer.update()
    after = _island_scene(sketch_object, atoll)
    for got, want in zip(after["island"]["rings"], before["island"]["rings"], strict=True):
        np.testing.assert_allclose(got["points"], want["points"], atol=1e-2)
    np.testing.assert_allclose(after["island"]["profile"]["points"], before["island"]["profile"]["points"], atol=1e-2)
    # Not an all-abyss plate: the island still rises above the water as it did.
    heights = [atoll.generate_island(s).height for s in (before, after)]
    np.testing.assert_allclose(heights[1], heights[0], atol=1e-2)
    assert heights[1].max() > 100.0


def test_turning_the_sketch_about_z_turns_the_island_and_keeps_its_profile(sketch_object, atoll):
    obj = sketch_object
    before = _island_scene(obj, atoll)
    obj.rotation_euler = (0.0, 0.0, math.radians(90.0))
    bpy.context.view_layer.update()
    after = _island_scene(obj, atoll)
    for got, want in zip(after["island"]["rings"], before["island"]["rings"], strict=True):
        np.testing.assert_allclose(got["points"], _turn(want["points"], 90.0), atol=1e-2)
    # The profile was drawn along the sketch's X axis, which now points along world Y: it keeps
    # its 2 km extent (it had 0.5 mm when read along world X) and its shape.
    np.testing.assert_allclose(after["island"]["profile"]["points"], before["island"]["profile"]["points"], atol=1e-2)
    islands = [atoll.generate_island(s) for s in (before, after)]
    land = [float((i.height > 0.0).sum()) for i in islands]
    assert land[1] == pytest.approx(land[0], rel=0.05)
    assert islands[1].height.max() == pytest.approx(islands[0].height.max(), rel=0.01)


def test_location_rotation_and_scale_together(sketch_object, atoll):
    obj = sketch_object
    before = sketch.read_sketch(obj)
    default = atoll.generate_island(sketch.scene_from_sketch(obj, {"resolution": 64}, atoll.default_scene()))
    default_land = float((default.height > 0.0).sum()) * default.cell_size[0] * default.cell_size[1]
    obj.location = (300.0, -200.0, 0.0)
    obj.rotation_euler = (math.radians(90.0), 0.0, math.radians(30.0))
    obj.scale = (2.0, 2.0, 2.0)
    bpy.context.view_layer.update()
    after = sketch.read_sketch(obj)
    for got, want in zip(_rings(after), _rings(before), strict=True):
        np.testing.assert_allclose(got, _turn(2.0 * want, 30.0) + [300.0, -200.0], atol=1e-2)
    profile_before, profile_after = np.asarray(before["profile"]), np.asarray(after["profile"])
    np.testing.assert_allclose(np.ptp(profile_after[:, 0]), 2.0 * np.ptp(profile_before[:, 0]), rtol=1e-5)
    np.testing.assert_allclose(profile_after[:, 1], 2.0 * profile_before[:, 1], atol=1e-2)
    scene = sketch.scene_from_sketch(obj, {"resolution": 64}, atoll.default_scene())
    island = atoll.generate_island(scene)
    land = float((island.height > 0.0).sum()) * island.cell_size[0] * island.cell_size[1]
    assert land == pytest.approx(4.0 * default_land, rel=0.1)  # twice as wide as the default island, not 0.33 m


def test_strokes_drawn_after_the_sketch_was_tilted_are_read_in_the_world_views(sketch_object, atoll):
    obj = sketch_object
    before = sketch.read_sketch(obj)
    obj.rotation_euler = (math.radians(90.0), 0.0, 0.0)
    bpy.context.view_layer.update()
    # Redraw every layer so that its world points are the untilted sketch's: as if the artist had
    # drawn in the world's Top and Front views on the tilted object.
    to_local = np.linalg.inv(np.array(obj.matrix_world))
    for layer in obj.data.layers:
        world = positions(obj, layer.name).astype(np.float64)
        local = world @ to_local[:3, :3].T + to_local[:3, 3]
        set_positions(obj, layer.name, local)
    after = sketch.read_sketch(obj)
    for got, want in zip(_rings(after), _rings(before), strict=True):
        np.testing.assert_allclose(got, want, atol=1e-2)
    np.testing.assert_allclose(after["profile"], before["profile"], atol=1e-2)


def test_rings_seen_edge_on_are_refused_with_the_reason(sketch_object, atoll):
    obj = sketch_object
    p = positions(obj, "island")
    p[:, 1] = p[:, 1] * 1e-5
    set_positions(obj, "island", p)
    with pytest.raises(atoll.sketch.EdgeOnSketchError, match=r"Layer 'island': the ring is seen edge-on in the top view"):
        sketch.read_sketch(obj)
    before = snapshot()
    with pytest.raises(RuntimeError, match=r"the ring is seen edge-on"):
        bpy.ops.atoll.island_from_sketch("EXEC_DEFAULT")
    assert snapshot() == before


def test_a_profile_seen_edge_on_is_refused_and_a_tilted_object_is_named(sketch_object, atoll):
    obj = sketch_object
    p = positions(obj, "profile")
    p[:, 0] = p[0, 0] + (p[:, 0] - p[0, 0]) * 1e-6
    set_positions(obj, "profile", p)
    with pytest.raises(atoll.sketch.EdgeOnSketchError, match=r"Layer 'profile': the profile is seen edge-on"):
        sketch.read_sketch(obj)
    obj.rotation_euler = (math.radians(90.0), 0.0, 0.0)
    bpy.context.view_layer.update()
    with pytest.raises(atoll.sketch.EdgeOnSketchError, match=r"the sketch object is rotated 90° about X"):
        sketch.read_sketch(obj)
