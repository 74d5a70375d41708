"""Per-stroke wind: each wind stroke carries its own strength and width as stroke attributes,
edited from the sidebar, read into the scene and kept by presets (addon/ui/wind_strokes.py)."""

import bpy
import numpy as np
import pytest
from gp_tools import LayoutRecorder

from addon import sketch
from addon.ui import panel


def _wind(obj, atoll, values=None):
    return sketch.scene_from_sketch(obj, values or {}, atoll.default_scene())["island"]["wind"]


def _height(obj, atoll):
    scene = sketch.scene_from_sketch(obj, {"resolution": 96}, atoll.default_scene())
    return np.asarray(atoll.generate_island(scene).height, dtype=np.float64)


def test_a_stroke_with_its_own_values_keeps_them_and_the_others_take_the_sidebars(sketch_object, atoll):
    obj = sketch_object
    assert bpy.ops.atoll.wind_stroke(stroke=1, strength=40.0, width=600.0) == {"FINISHED"}
    wind = _wind(obj, atoll, {"wind_strength": 250.0, "wind_width": 300.0})
    assert (wind[0]["strength"], wind[0]["width"]) == (250.0, 300.0)
    assert (wind[1]["strength"], wind[1]["width"]) == (40.0, 600.0)
    # Handed back, the stroke takes the sidebar's values again.
    assert bpy.ops.atoll.wind_stroke(stroke=1, own=False) == {"FINISHED"}
    wind = _wind(obj, atoll, {"wind_strength": 250.0, "wind_width": 300.0})
    assert (wind[1]["strength"], wind[1]["width"]) == (250.0, 300.0)


def test_one_strokes_strength_moves_the_terrain_only_near_that_stroke(sketch_object, atoll):
    obj = sketch_object
    strokes = sketch.read_sketch(obj)["wind"]
    calm = _height(obj, atoll)
    assert bpy.ops.atoll.wind_stroke(stroke=0, strength=0.0, width=240.0) == {"FINISHED"}
    without_first = _height(obj, atoll)
    island = atoll.generate_island(sketch.scene_from_sketch(obj, {"resolution": 96}, atoll.default_scene()))
    xs, ys = island.positions()

    def near(points):
        p = np.asarray(points)
        d = np.min(np.hypot(xs[..., None] - p[:, 0], ys[..., None] - p[:, 1]), axis=-1)
        return d < 300.0

    changed = np.abs(without_first - calm) > 1.0
    # Switching stroke 0 off changes the terrain around stroke 0 and leaves stroke 1's side alone.
    assert changed[near(strokes[0])].mean() > 0.05
    far_from_first = near(strokes[1]) & ~near(strokes[0])
    assert changed[far_from_first].mean() < 0.01 * max(changed[near(strokes[0])].mean(), 1e-9) + 0.01


def test_bad_stroke_index_is_refused_and_changes_nothing(sketch_object, atoll):
    before = _wind(sketch_object, atoll)
    with pytest.raises(RuntimeError, match="there is no stroke 7"):
        bpy.ops.atoll.wind_stroke(stroke=7, strength=10.0, width=100.0)
    assert _wind(sketch_object, atoll) == before


def test_presets_keep_each_strokes_wind(sketch_object, atoll, tmp_path, monkeypatch):
    monkeypatch.setenv("ATOLL_ISLAND_PRESETS", str(tmp_path))
    assert bpy.ops.atoll.wind_stroke(stroke=1, strength=55.0, width=400.0) == {"FINISHED"}
    assert bpy.ops.atoll.save_island_preset(name="Two winds") == {"FINISHED"}
    assert bpy.ops.atoll.apply_island_preset(preset="atoll") == {"FINISHED"}
    assert sketch.read_wind_parameters(sketch_object) == [None, None]
    assert bpy.ops.atoll.apply_island_preset(preset="file:Two winds") == {"FINISHED"}
    assert sketch.read_wind_parameters(sketch_object) == [None, {"strength": 55.0, "width": 400.0}]


def test_the_wind_panel_lists_every_stroke(sketch_object, atoll):
    assert bpy.ops.atoll.wind_stroke(stroke=0, strength=12.0, width=80.0) == {"FINISHED"}
    log = []
    stand_in = type("Panel", (), {"layout": LayoutRecorder(log), "section": "wind"})()
    panel.ATOLL_PT_wind.draw(stand_in, bpy.context)
    labels = [text for kind, text in log if kind == "label"]
    assert "0: 12 m, σ 80 m" in labels
    assert any(text.startswith("1: 180 m, σ 240 m (default)") for text in labels)
    assert log.count(("operator", "atoll.wind_stroke")) == 2
