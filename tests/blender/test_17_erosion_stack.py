"""The erosion stack: each Erode on an island is recorded, applied again when the island is
rebuilt from a changed sketch, and one step can be removed (addon/erosion_stack.py)."""

import bpy
import numpy as np
import pytest
from gp_tools import LayoutRecorder, activate, positions, set_positions, world_vertices

from addon import erosion_stack, scene_build
from addon.ui import panel

RAIN = {"preset": "rain", "particles": 200, "iterations": 2}
SHORT_RAIN = {"preset": "rain", "particles": 300, "iterations": 1, "seed": 7}


def _island(**kwargs):
    assert bpy.ops.atoll.island_from_sketch(resolution=40, **kwargs) == {"FINISHED"}
    return activate(bpy.data.objects[scene_build.ISLAND_NAME])


def _heights(obj):
    return world_vertices(obj)[:, 2].copy()


def _erode(obj, values):
    activate(obj)
    assert bpy.ops.atoll.erode(**values) == {"FINISHED"}


def _reshape(sketch_object):
    p = positions(sketch_object, "lagoon")
    p[:, :2] *= 1.05
    set_positions(sketch_object, "lagoon", p)


def test_a_rebuild_applies_the_recorded_erosions_again(sketch_object):
    island = _island()
    _erode(island, RAIN)
    _erode(island, SHORT_RAIN)
    steps = erosion_stack.steps_of(island)
    assert [s["values"]["preset"] for s in steps] == ["rain", "rain"]
    assert [s["values"]["particles"] for s in steps] == [200, 300]
    _reshape(sketch_object)
    rebuilt = _island()  # no confirmation asked: nothing is lost
    stacked = _heights(rebuilt)
    assert len(erosion_stack.steps_of(rebuilt)) == 2
    assert "2 erosions re-applied" in bpy.context.scene.atoll.last_stats
    # The control: the reshaped sketch's island without its erosions, eroded by hand.
    plain = _heights(_island(reapply_erosions=False))
    assert erosion_stack.steps_of(rebuilt) == []
    assert np.abs(stacked - plain).max() > 0.1
    _erode(rebuilt, RAIN)
    _erode(rebuilt, SHORT_RAIN)
    np.testing.assert_array_equal(_heights(rebuilt), stacked)


def test_removing_a_step_keeps_the_others(sketch_object):
    island = _island()
    _erode(island, RAIN)
    _erode(island, SHORT_RAIN)
    activate(island)
    assert bpy.ops.atoll.remove_erosion_step(index=0) == {"FINISHED"}
    after = _heights(island)
    assert [s["values"]["particles"] for s in erosion_stack.steps_of(island)] == [300]
    # The control: the island as built, with the second erosion only.
    _island(reapply_erosions=False)
    _erode(island, SHORT_RAIN)
    np.testing.assert_array_equal(_heights(island), after)
    with pytest.raises(RuntimeError, match="there is no step 5"):
        bpy.ops.atoll.remove_erosion_step(index=4)


def test_the_panel_lists_the_stack(sketch_object):
    island = _island()
    _erode(island, RAIN)
    log = []
    stand_in = type("Panel", (), {"layout": LayoutRecorder(log)})()
    panel.ATOLL_PT_erosion.draw(stand_in, bpy.context)
    assert ("label", "1. rain, 200 × 2") in log
    assert ("operator", "atoll.remove_erosion_step") in log


def test_removing_a_step_from_an_island_whose_scene_is_broken_changes_nothing(sketch_object):
    import json

    island = _island()
    _erode(island, RAIN)
    scene = json.loads(island[scene_build.SCENE_PROPERTY])
    scene["island"]["rings"][1]["points"] = scene["island"]["rings"][3]["points"]  # crossing rings
    island[scene_build.SCENE_PROPERTY] = json.dumps(scene)
    before = _heights(island)
    activate(island)
    with pytest.raises(RuntimeError, match="beach"):
        bpy.ops.atoll.remove_erosion_step(index=0)
    np.testing.assert_array_equal(_heights(island), before)
    assert len(erosion_stack.steps_of(island)) == 1
