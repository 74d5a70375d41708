"""atoll.profile_landmarks: the rings' mean radii the engine reads the profile at, and the ticks
that show them on the profile."""

import numpy as np
import pytest

import atoll
from atoll import profile_landmarks
from atoll.sketch import SketchError


def _ellipse(a, b, centre=(0.0, 0.0), n=720):
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.column_stack([centre[0] + a * np.cos(t), centre[1] + b * np.sin(t)]).tolist()


def _scene(axes, centre=(0.0, 0.0), profile=None):
    scene = atoll.default_scene()
    island = scene["island"]
    island["rings"] = [
        {"region": name, "points": _ellipse(a, b, centre), "closed": True}
        for name, (a, b) in zip(atoll.sketch.RING_LAYERS, axes, strict=True)
    ]
    if profile is not None:
        island["profile"] = {"points": profile}
    return scene


def _polar_mean(a, b, n=200_000):
    """Angle-averaged polar radius of an ellipse about its centre, r(t) = ab / sqrt((b cos t)² + (a sin t)²),
    by the trapezoidal rule over a period (uniform samples, the closing one being the first)."""
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    r = a * b / np.sqrt((b * np.cos(t)) ** 2 + (a * np.sin(t)) ** 2)
    return float(r.mean())


def test_circles_give_their_radii():
    radii = [300.0, 400.0, 900.0, 1100.0, 1700.0]
    scene = _scene([(r, r) for r in radii], centre=(250.0, -40.0))
    got = profile_landmarks.ring_mean_radii(scene)
    assert np.allclose(got, radii, rtol=1e-3)


def test_ellipses_give_the_mean_of_their_polar_radius():
    axes = [(300.0, 150.0), (380.0, 200.0), (800.0, 500.0), (1000.0, 620.0), (1500.0, 1100.0)]
    got = profile_landmarks.ring_mean_radii(_scene(axes))
    expected = [_polar_mean(a, b) for a, b in axes]
    assert np.allclose(got, expected, rtol=1e-3)
    # the angle average, neither the axes' mean nor the vertices' mean distance
    assert abs(got[0] - 225.0) > 5.0


def test_rings_the_engine_refuses_are_refused_naming_the_layer():
    axes = [(300.0, 300.0), (400.0, 400.0), (900.0, 350.0), (1100.0, 1100.0), (1700.0, 1700.0)]
    with pytest.raises(SketchError, match="Layer 'lagoon'.*enclose the previous"):
        profile_landmarks.ring_mean_radii(_scene(axes))
    scene = _scene([(r, r) for r in (300.0, 400.0, 900.0, 1100.0, 1700.0)])
    scene["island"]["center"] = [1000.0, 0.0]
    with pytest.raises(SketchError, match="Layer 'island'.*not inside"):
        profile_landmarks.ring_mean_radii(scene)


def test_ticks_stand_on_the_profile_at_the_mean_radii():
    radii = [300.0, 400.0, 900.0, 1100.0, 1700.0]
    profile = [[0.0, 200.0], [500.0, 0.0], [2000.0, -300.0]]
    scene = _scene([(r, r) for r in radii], centre=(100.0, 50.0), profile=profile)
    ticks = profile_landmarks.landmark_ticks(scene)
    assert [t["region"] for t in ticks] == list(atoll.sketch.RING_LAYERS)
    for tick, radius in zip(ticks, radii, strict=True):
        expected = np.interp(radius, [0.0, 500.0, 2000.0], [200.0, 0.0, -300.0])
        assert tick["radius"] == pytest.approx(radius, rel=1e-3)
        assert tick["height"] == pytest.approx(expected, abs=0.5)
        low, high = tick["points"]
        assert low[:2] == pytest.approx([100.0 + tick["radius"], 50.0])
        assert high[:2] == pytest.approx(low[:2])
        assert high[2] - low[2] == pytest.approx(0.04 * 500.0)  # 4 % of the profile's extent
        assert 0.5 * (low[2] + high[2]) == pytest.approx(tick["height"])


def test_ticks_follow_the_direction_the_start_and_the_way_the_profile_is_drawn():
    radii = [300.0, 400.0, 900.0, 1100.0, 1700.0]
    # drawn towards -s, with a flat profile (the tick is at least 1 m)
    scene = _scene([(r, r) for r in radii], profile=[[0.0, 5.0], [-2000.0, 5.2]])
    direction = (np.cos(0.5), np.sin(0.5))
    ticks = profile_landmarks.landmark_ticks(scene, profile_direction=direction, profile_start=(10.0, 20.0))
    for tick in ticks:
        low, high = tick["points"]
        assert low[:2] == pytest.approx([10.0 - tick["radius"] * direction[0], 20.0 - tick["radius"] * direction[1]])
        assert high[2] - low[2] == pytest.approx(1.0)
    ticks = profile_landmarks.landmark_ticks(scene, tick_height=30.0)
    assert ticks[0]["points"][1, 2] - ticks[0]["points"][0, 2] == pytest.approx(30.0)


def test_the_engine_reads_the_profile_at_these_radii_on_a_stretched_island():
    """Every sample's height is the profile at s(x~), s mapped with ring_mean_radii: the engine's
    own mean radii, not just close ones (no subsidence, corals or wind to change the profile)."""
    scene = atoll.default_scene()
    island = scene["island"]
    centre = np.array(atoll.sketch.scene_centre(scene))
    for ring in island["rings"]:
        p = np.asarray(ring["points"]) - centre
        ring["points"] = (centre + p * [1.8, 0.8]).tolist()
    island.update(subsidence=0.0, wind=[], center=centre.tolist())
    island["coral"]["enabled"] = False
    island["grid"]["resolution"] = [96, 96]
    radii = np.array(profile_landmarks.ring_mean_radii(scene))
    result = atoll.generate_island(scene)
    xt = result.xtilde.astype(np.float64)
    knots = np.concatenate([[0.0], radii])
    k = np.clip(np.floor(xt).astype(int), 0, 4)
    width = np.where(k < 4, knots[np.minimum(k + 1, 5)] - knots[k], radii[4] - radii[3])
    s = knots[k] + (xt - k) * width
    r, z, _ = profile_landmarks.profile_heights(island["profile"]["points"])
    assert np.abs(np.interp(s, r, z) - result.height).max() < 0.01
