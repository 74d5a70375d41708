"""Show Profile Landmarks: one tick per ring on the sketch's profile, at the ring's mean radius,
where the engine reads the profile point that lands on that ring (x~ = ring index + 1)."""

import math

import bpy
import numpy as np
import pytest
from gp_tools import LayoutRecorder, drawing, positions, set_positions, snapshot

from addon import profile_ticks, sketch
from addon.ui import panel

RINGS = ("island", "beach", "lagoon", "reef", "abyss")


def _brute_force_mean_radius(ring_xy, centre, bins=1440, per_edge=400):
    """Mean over *bins* directions of the ring's farthest distance from *centre* in that
    direction: the ring densely resampled, its points binned by polar angle, the largest
    distance of each bin kept."""
    p = np.asarray(ring_xy, dtype=np.float64)
    q = np.roll(p, -1, axis=0)
    f = np.linspace(0.0, 1.0, per_edge, endpoint=False)[:, None, None]
    dense = (p + f * (q - p)).reshape(-1, 2) - centre
    angle = np.mod(np.arctan2(dense[:, 1], dense[:, 0]), 2.0 * np.pi)
    index = np.minimum((angle / (2.0 * np.pi) * bins).astype(int), bins - 1)
    farthest = np.zeros(bins)
    np.maximum.at(farthest, index, np.hypot(dense[:, 0], dense[:, 1]))
    assert (farthest > 0.0).all()
    return float(farthest.mean())


def _read_scene(obj, atoll):
    return sketch.scene_from_sketch(obj, {}, atoll.default_scene())


def _tick_strokes(obj, placement=None):
    return sketch.read_layer_strokes(obj, profile_ticks.LAYER_NAME, placement=placement)


def _profile_only(scene, resolution=128):
    """The scene's island with the profile alone shaping it: no subsidence, corals or wind."""
    island = scene["island"]
    island.update(subsidence=0.0, wind=[])
    island["coral"]["enabled"] = False
    island["grid"]["resolution"] = [resolution, resolution]
    return scene


def _heights_on_the_rings_along_x(atoll, scene, centre, samples=4096):
    """Along a transect from the centre towards +X (a grid of *samples* x 2 samples, 0.5 m
    across): the island's height where x~ reaches each ring (1 ... 5), linear between the two
    samples around it; and the transect's (x, x~)."""
    reach = 1.2 * max(np.abs(np.asarray(r["points"])[:, 0] - centre[0]).max() for r in scene["island"]["rings"])
    scene["island"]["grid"] = {"resolution": [samples, 2], "size": [2.0 * reach, 1.0], "center": list(centre)}
    result = atoll.generate_island(scene)
    xs, _ = result.positions()
    ahead = xs[0] > centre[0]
    xt, h = result.xtilde[0][ahead].astype(np.float64), result.height[0][ahead].astype(np.float64)
    assert (np.diff(xt) > 0.0).all() and xt[-1] > len(RINGS)
    return [float(np.interp(k + 1.0, xt, h)) for k in range(len(RINGS))], (xs[0][ahead], xt)


def _check_ticks_at_the_mean_radii(obj, atoll):
    scene = _read_scene(obj, atoll)
    centre = np.array(atoll.sketch.scene_centre(scene))
    assert bpy.ops.atoll.update_profile_ticks() == {"FINISHED"}
    strokes = _tick_strokes(obj)
    assert len(strokes) == len(RINGS)
    profile = sketch.read_layer_strokes(obj, "profile")[0][0]
    start = profile[0]  # drawn from the centre outwards along +X
    radii = []
    for (points, cyclic), ring in zip(strokes, scene["island"]["rings"], strict=True):
        assert not cyclic and len(points) == 2
        assert points[0][:2] == pytest.approx(points[1][:2], abs=1e-3)  # vertical
        expected = _brute_force_mean_radius(ring["points"], centre)
        radius = points[0][0] - start[0]
        assert radius == pytest.approx(expected, rel=0.01)
        assert points[0][1] == pytest.approx(start[1], abs=1e-3)  # in the profile's plane
        # spanning the profile's height there
        height = np.interp(radius, profile[:, 0] - start[0], profile[:, 2])
        assert points[0][2] < height < points[1][2]
        assert 0.5 * (points[0][2] + points[1][2]) == pytest.approx(height, abs=0.05)
        radii.append(radius)
    return scene, centre, strokes, np.array(radii)


def test_ticks_mark_the_profile_points_the_engine_puts_on_the_rings(sketch_object, atoll):
    scene, centre, strokes, radii = _check_ticks_at_the_mean_radii(sketch_object, atoll)
    result = atoll.generate_island(_profile_only(scene))
    # The engine maps the profile with these radii: every sample is the profile at s(x~).
    xt = result.xtilde.astype(np.float64)
    knots = np.concatenate([[0.0], radii])
    k = np.clip(np.floor(xt).astype(int), 0, 4)
    width = np.where(k < 4, knots[np.minimum(k + 1, 5)] - knots[k], radii[4] - radii[3])
    profile = np.asarray(scene["island"]["profile"]["points"])
    expected = np.interp(knots[k] + (xt - k) * width, profile[:, 0], profile[:, 1])
    assert np.abs(expected - result.height).max() < 0.05  # ticks stored as float32
    # Along the profile's direction the island has each tick's height on its ring.
    on_rings, _ = _heights_on_the_rings_along_x(atoll, scene, centre)
    ticks = [0.5 * (p[0][2] + p[1][2]) for p, _ in strokes]
    np.testing.assert_allclose(on_rings, ticks, atol=0.5)


def test_on_a_stretched_island_the_ticks_move_to_the_new_mean_radii(sketch_object, atoll):
    obj = sketch_object
    centre = np.array(atoll.sketch.scene_centre(_read_scene(obj, atoll)))
    assert bpy.ops.atoll.update_profile_ticks() == {"FINISHED"}
    before = np.array([p[0][0] for p, _ in _tick_strokes(obj)])
    for name in RINGS:
        points = positions(obj, name).astype(np.float64)
        points[:, 0] = centre[0] + 1.8 * (points[:, 0] - centre[0])
        points[:, 1] = centre[1] + 0.8 * (points[:, 1] - centre[1])
        set_positions(obj, name, points)
    scene, centre, strokes, radii = _check_ticks_at_the_mean_radii(obj, atoll)
    after = np.array([p[0][0] for p, _ in strokes])
    assert (after - before > 0.1 * (before - centre[0])).all()  # farther out, not where they were
    on_rings, (xs, xt) = _heights_on_the_rings_along_x(atoll, _profile_only(scene), centre)
    ticks = [0.5 * (p[0][2] + p[1][2]) for p, _ in strokes]
    np.testing.assert_allclose(on_rings, ticks, atol=0.5)
    # The profile is stretched along X: each ring lies farther out than its tick, so the island
    # has a landmark's height where the ring crosses the front axis, not under the tick.
    for k, x in enumerate(after):
        assert np.interp(x, xs, xt) < k + 1 - 0.1


@pytest.mark.parametrize("rotation", [(0.0, 0.0, 30.0), (35.0, -20.0, 30.0)])
def test_ticks_on_a_moved_and_turned_sketch_stand_in_its_front_view(sketch_object, atoll, rotation):
    obj = sketch_object
    obj.location = (300.0, -200.0, 5.0)
    obj.rotation_euler = [math.radians(a) for a in rotation]
    obj.scale = (1.5, 1.5, 1.5)
    bpy.context.view_layer.update()
    assert bpy.ops.atoll.update_profile_ticks() == {"FINISHED"}
    placement, direction = atoll.sketch.sketch_placement(np.array(obj.matrix_world))
    assert direction == pytest.approx([math.cos(math.radians(30.0)), math.sin(math.radians(30.0))])
    scene = _read_scene(obj, atoll)
    profile = sketch.read_layer_strokes(obj, "profile", placement=placement)[0][0]
    start = profile[0, :2]
    expected = atoll.profile_landmarks.landmark_ticks(scene, direction, profile_start=start)
    got = _tick_strokes(obj, placement)
    for (points, _), tick in zip(got, expected, strict=True):
        np.testing.assert_allclose(points, tick["points"], atol=0.05)
        # on the profile's line, at the ring's mean radius (scaled with the sketch) from its start
        offset = points[0][:2] - start
        assert abs(offset[0] * direction[1] - offset[1] * direction[0]) < 0.05
        assert offset @ direction == pytest.approx(tick["radius"], abs=0.05)
    radii = [t["radius"] for t in expected]
    assert radii[0] == pytest.approx(1.5 * 420.1, rel=0.01)


def test_the_ticks_layer_is_locked_and_never_read(sketch_object, atoll):
    obj = sketch_object
    active = obj.data.layers.active.name
    before = _read_scene(obj, atoll)
    assert bpy.ops.atoll.update_profile_ticks() == {"FINISHED"}
    layer = obj.data.layers[profile_ticks.LAYER_NAME]
    assert layer.lock and obj.data.layers.active.name == active
    # each tick in its own material, coloured as its ring
    indices = [s.material_index for s in drawing(obj, profile_ticks.LAYER_NAME).strokes]
    names = [obj.data.materials[i].name for i in indices]
    assert names == [f"Atoll Sketch profile_ticks {name}" for name in RINGS]
    for index, name in zip(indices, RINGS, strict=True):
        ring = obj.data.materials[f"Atoll Sketch {name}"].grease_pencil.color[:]
        assert obj.data.materials[index].grease_pencil.color[:] == pytest.approx(ring)
    assert _read_scene(obj, atoll) == before
    # drawn again, not added to
    assert bpy.ops.atoll.update_profile_ticks() == {"FINISHED"}
    assert len(_tick_strokes(obj)) == len(RINGS) and len(obj.data.layers) == len(RINGS) + 3
    assert _read_scene(obj, atoll) == before


def test_a_sketch_that_cannot_be_read_changes_nothing(sketch_object):
    obj = sketch_object
    assert bpy.ops.atoll.update_profile_ticks() == {"FINISHED"}
    ticks = positions(obj, profile_ticks.LAYER_NAME).copy()
    drawing(obj, "island").remove_strokes()
    state = snapshot()
    materials = [m.name for m in obj.data.materials]
    with pytest.raises(RuntimeError, match="island"):
        bpy.ops.atoll.update_profile_ticks()
    assert snapshot() == state and [m.name for m in obj.data.materials] == materials
    np.testing.assert_array_equal(positions(obj, profile_ticks.LAYER_NAME), ticks)


def test_rings_the_engine_refuses_draw_no_ticks(sketch_object):
    obj = sketch_object
    beach = positions(obj, "beach")
    centre = beach.mean(axis=0)
    set_positions(obj, "beach", centre + 0.5 * (beach - centre))  # inside the island ring
    with pytest.raises(RuntimeError, match="beach"):
        bpy.ops.atoll.update_profile_ticks()
    assert obj.data.layers.get(profile_ticks.LAYER_NAME) is None


def test_the_sidebar_has_the_button(sketch_object):
    log = []
    panel.ATOLL_PT_island.draw(type("FakePanel", (), {"layout": LayoutRecorder(log)})(), bpy.context)
    assert ("operator", "atoll.update_profile_ticks") in log
    assert log.index(("operator", "atoll.update_profile_ticks")) < log.index(("operator", "atoll.island_from_sketch"))


def test_shown_ticks_follow_a_preset_and_a_rebuild(sketch_object, atoll):
    assert bpy.ops.atoll.update_profile_ticks() == {"FINISHED"}
    before = [p[0][0] for p, _ in _tick_strokes(sketch_object)]
    assert bpy.ops.atoll.apply_island_preset(preset="fringing_reef") == {"FINISHED"}
    start = sketch.read_layer_strokes(sketch_object, "profile")[0][0][0]
    after = [p[0][0] - start[0] for p, _ in _tick_strokes(sketch_object)]
    np.testing.assert_allclose(after, [900.0, 960.0, 1060.0, 1250.0, 1900.0], rtol=2e-3)
    assert not np.allclose(after, np.asarray(before) - start[0], rtol=0.01)
    # Island from Sketch redraws them too, after the rings were reshaped by hand.
    p = positions(sketch_object, "abyss")
    p[:, :2] *= 1.1
    set_positions(sketch_object, "abyss", p)
    assert bpy.ops.atoll.island_from_sketch(resolution=32) == {"FINISHED"}
    abyss = _tick_strokes(sketch_object)[4][0][0][0] - start[0]
    assert abyss == pytest.approx(1.1 * 1900.0, rel=2e-3)
