"""Bad sketches: Island from Sketch reports an error naming the problem and changes nothing."""

import types

import bpy
import numpy as np
import pytest
from gp_tools import drawing, positions, set_positions, snapshot

from addon import engine, scene_build
from addon.ui import ops, props


def _remove_all_beach_points(obj):
    drawing(obj, "beach").remove_strokes()


def _trim_beach_to_one_point(obj):
    drawing(obj, "beach").resize_strokes(sizes=[1], indices=[0])


def _remove_abyss_layer(obj):
    obj.data.layers.remove(obj.data.layers["abyss"])


def _lagoon_crosses_reef(obj):
    reef = positions(obj, "reef")
    reef_radius = np.hypot(reef[:, 0], reef[:, 1]).mean()
    lagoon = positions(obj, "lagoon")
    centre = lagoon.mean(axis=0)
    # stretch the lagoon along x so that it pokes out of the reef ring on both sides
    lagoon[:, 0] = centre[0] + (lagoon[:, 0] - centre[0]) * (1.3 * reef_radius / np.ptp(lagoon[:, 0]) * 2)
    set_positions(obj, "lagoon", lagoon)


def _island_ring_far_away(obj):
    island = positions(obj, "island")
    abyss = positions(obj, "abyss")
    island[:, 0] += 3.0 * np.ptp(abyss[:, 0])
    set_positions(obj, "island", island)


def _nan_in_reef(obj):
    reef = positions(obj, "reef")
    reef[3, 1] = np.nan
    set_positions(obj, "reef", reef)


def _profile_backwards(obj):
    profile = positions(obj, "profile")
    middle = len(profile) // 2
    profile[middle, 0] = profile[0, 0] - 0.5 * (profile[-1, 0] - profile[0, 0])
    set_positions(obj, "profile", profile)


def _empty_profile_layer(obj):
    drawing(obj, "profile").remove_strokes()


CASES = [
    (_remove_all_beach_points, r"beach"),
    (_trim_beach_to_one_point, r"beach.*1 point"),
    (_remove_abyss_layer, r"abyss.*missing"),
    (_lagoon_crosses_reef, r"lagoon|reef"),
    (_island_ring_far_away, r"island|cent"),
    (_nan_in_reef, r"reef.*non-finite"),
    (_profile_backwards, r"profile"),
    (_empty_profile_layer, r"profile.*no strokes"),
]


@pytest.fixture(params=[False, True], ids=["fresh", "after-an-island"])
def prior_island(request, sketch_object):
    """Run each case on a file without and with a previous result."""
    if request.param:
        assert bpy.ops.atoll.island_from_sketch(resolution=32) == {"FINISHED"}
    return request.param


@pytest.mark.parametrize("damage, message", CASES, ids=[c[0].__name__.strip("_") for c in CASES])
def test_bad_sketch_is_reported_and_changes_nothing(sketch_object, prior_island, damage, message):
    damage(sketch_object)
    bpy.context.view_layer.update()
    before = snapshot()
    with pytest.raises(RuntimeError, match=r"(?i)error: .*(" + message + ")"):
        bpy.ops.atoll.island_from_sketch(resolution=32)
    assert snapshot() == before


class _FakeOperator(types.SimpleNamespace):
    """Stand-in for the operator instance, to see execute()'s return value (bpy.ops
    raises instead of returning when an ERROR was reported)."""

    def __init__(self, **values):
        super().__init__(**{"reapply_erosions": True, **values}, reports=[])
        self.properties = types.SimpleNamespace(is_property_set=lambda name: True)

    def report(self, kind, message):
        self.reports.append((kind, message))

    def _sync_from_scene(self, context):
        ops.ATOLL_OT_island_from_sketch._sync_from_scene(self, context)


def test_execute_returns_cancelled_with_an_error_report(sketch_object):
    _remove_all_beach_points(sketch_object)
    before = snapshot()
    values = props.parameter_values(bpy.context.scene.atoll)
    values["resolution"] = 32
    fake = _FakeOperator(**values)
    result = ops.ATOLL_OT_island_from_sketch.execute(fake, bpy.context)
    assert result == {"CANCELLED"}
    assert len(fake.reports) == 1
    kind, text = fake.reports[0]
    assert kind == {"ERROR"} and "beach" in text
    assert snapshot() == before


def test_unexpected_exceptions_do_not_escape(sketch_object, monkeypatch):
    def explode(*args, **kwargs):
        raise ZeroDivisionError("boom")

    monkeypatch.setattr(scene_build, "_island_mesh", explode)
    before = snapshot()
    with pytest.raises(RuntimeError, match="ZeroDivisionError: boom"):
        bpy.ops.atoll.island_from_sketch(resolution=32)
    assert snapshot() == before


def test_no_sketch_greys_out_the_button():
    assert not bpy.ops.atoll.island_from_sketch.poll()
    with pytest.raises(RuntimeError, match="Select the Atoll Sketch"):
        bpy.ops.atoll.island_from_sketch()


def test_missing_engine_is_explained(monkeypatch):
    monkeypatch.setattr(engine, "_atoll", None)
    monkeypatch.setattr(engine, "_import_error", "ModuleNotFoundError: No module named 'atoll'")
    assert not bpy.ops.atoll.new_island_sketch.poll()
    with pytest.raises(RuntimeError, match="engine is missing"):
        bpy.ops.atoll.new_island_sketch()
    with pytest.raises(engine.EngineMissingError, match="No module named 'atoll'"):
        engine.get()
    # The settings still get their (schema) defaults without the engine.
    assert props.scene_defaults()["resolution"] == 256


def test_a_failure_while_building_removes_what_it_made(sketch_object, monkeypatch):
    def explode(*args, **kwargs):
        raise RuntimeError("material trouble")

    monkeypatch.setattr(scene_build, "build_water_material", explode)
    before = snapshot()
    with pytest.raises(RuntimeError, match="material trouble"):
        bpy.ops.atoll.island_from_sketch(resolution=32)
    assert snapshot() == before
