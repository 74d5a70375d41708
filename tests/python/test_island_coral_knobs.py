"""The coral parameters do what their names say (§2.4.5): the lagoon and back-reef floors lie at
their depths (the piecewise-linear coral height field, in closed form from the parameters), and
the smoothness k is the width of the smooth maximum of eq. 2.7, |smax - max| <= W / k."""

import math

import numpy as np
import pytest

import atoll

#: max over x of x / (1 + e^x): the largest gap between smax(a, b, k) and max(a, b), times k.
W = max(x / (1.0 + math.exp(x)) for x in np.linspace(0.0, 5.0, 50001))
RAMP = 0.15  # the presence and levelling ramps, in x~ units (native/src/island/CoralReef.cpp)


def _island(resolution=160, **coral):
    scene = atoll.default_scene()
    scene["island"]["grid"]["resolution"] = [resolution, resolution]
    scene["island"]["coral"].update(coral)
    return scene, atoll.generate_island(scene)


def _target(xt, coral, water_level):
    """The coral height field h_coral(x~) from the parameters alone."""
    landmarks = [2.0, 3.0, 3.0 + coral["crest_start"], 4.0, 5.0]
    depths = [coral["lagoon_depth"], coral["back_reef_depth"], coral["crest_depth"], coral["crest_depth"], coral["photic_depth"]]
    return water_level - np.interp(xt, landmarks, depths)


@pytest.mark.parametrize("lagoon, back_reef", [(6.0, 3.0), (15.0, 8.0), (2.0, 1.0)])
def test_the_lagoon_and_back_reef_lie_at_their_depths(lagoon, back_reef):
    scene, island = _island(lagoon_depth=lagoon, back_reef_depth=back_reef)
    coral = scene["island"]["coral"]
    xt = np.asarray(island.xtilde, dtype=np.float64)
    # Where corals are fully present and the floor fully levelled: the lagoon and the back reef.
    inside = (xt >= 2.0 + RAMP) & (xt <= 3.0 + coral["crest_start"] - RAMP)
    assert inside.sum() > 500
    want = _target(xt[inside], coral, scene["island"]["water_level"])
    np.testing.assert_allclose(np.asarray(island.height, dtype=np.float64)[inside], want, rtol=0, atol=1e-3)


def test_a_deeper_lagoon_is_deeper_by_what_the_parameter_says():
    lagoon = atoll.REGIONS.index("lagoon")
    depths = {}
    for value in (6.0, 15.0):
        _, island = _island(lagoon_depth=value)
        depths[value] = -float(np.asarray(island.height)[np.asarray(island.regions) == lagoon].mean())
    # The floor goes linearly from the lagoon depth (beach ring) to the back-reef depth (lagoon
    # ring): 9 m more at the beach ring is about 4.5 m more on average, not the 0.1 m it used to be.
    assert depths[15.0] - depths[6.0] > 3.0


def test_smoothness_is_the_width_of_the_smooth_maximum():
    _, sharp = _island(smoothness=1e4)
    for k in (0.05, 0.5, 3.0):
        _, soft = _island(smoothness=k)
        gap = float(np.abs(np.asarray(soft.height, np.float64) - np.asarray(sharp.height, np.float64)).max())
        assert gap <= W / k + 1e-3
        assert gap >= 0.8 * W / k  # the fore reef crosses the ground: the bound is reached
