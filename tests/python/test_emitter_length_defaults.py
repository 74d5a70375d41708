"""atoll.erosion_scale.EMITTER_LENGTH_DEFAULTS are the engine's own defaults of the emitter lengths
a preset may leave out (they are scaled with the preset, so they must be what the engine would
use): a run with the key left out equals, bit for bit, the run with the Python default written,
and differs from a run with another value."""

import numpy as np
import pytest

import atoll
from atoll.erosion_scale import EMITTER_LENGTH_DEFAULTS

# A preset of each emitter kind that has length defaults, run small.
PRESET_OF_KIND = {"coast": "coastal", "surface": "underwater"}
COUNTS = {"particles": 30, "iterations": 1}


def _run(preset, emitter_patch):
    result = atoll.erode({"erosion": {"preset": preset, **COUNTS, "emitter": emitter_patch}})
    field = result.density if result.density is not None and np.size(result.density) else result.height
    return result.report, np.asarray(field)


CASES = [(kind, key, value) for kind, keys in EMITTER_LENGTH_DEFAULTS.items() for key, value in keys.items()]


@pytest.mark.parametrize("kind, key, value", CASES, ids=[f"{k}.{key}" for k, key, _ in CASES])
def test_the_python_default_is_the_engines(kind, key, value):
    preset = PRESET_OF_KIND[kind]
    left_out_report, left_out = _run(preset, {key: None})
    written_report, written = _run(preset, {key: value})
    assert left_out_report == written_report
    np.testing.assert_array_equal(left_out, written)
    other_report, other = _run(preset, {key: value * 1.5})
    assert other_report != written_report or not np.array_equal(other, written), f"{kind}.{key} changes nothing"
