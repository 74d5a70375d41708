"""Island presets: Darwin's three stages drawn into the sketch, and the artist's own saved, applied
and removed (addon/ui/island_presets.py, atoll.island_presets)."""

import json
import math

import bpy
import numpy as np
import pytest
from gp_tools import positions, set_positions, snapshot

from addon import scene_build, sketch


@pytest.fixture(autouse=True)
def preset_folder(tmp_path, monkeypatch):
    folder = tmp_path / "island_presets"
    monkeypatch.setenv("ATOLL_ISLAND_PRESETS", str(folder))
    return folder


def _island(atoll, preset):
    assert bpy.ops.atoll.apply_island_preset(preset=preset) == {"FINISHED"}
    bpy.context.scene.atoll.resolution = 128
    assert bpy.ops.atoll.island_from_sketch() == {"FINISHED"}
    obj = bpy.data.objects[scene_build.ISLAND_NAME]
    height = np.zeros(len(obj.data.vertices) * 3, dtype=np.float32)
    obj.data.vertices.foreach_get("co", height)
    regions = np.zeros(len(obj.data.vertices), dtype=np.int32)
    obj.data.attributes["region"].data.foreach_get("value", regions)
    return height.reshape(-1, 3)[:, 2], regions


def _region(atoll, name):
    return atoll.REGIONS.index(name)


def test_darwins_three_stages(sketch_object, atoll):
    stages = {name: _island(atoll, name) for name in ("fringing_reef", "barrier_reef", "atoll")}
    lagoon = {name: (r == _region(atoll, "lagoon")).sum() for name, (h, r) in stages.items()}
    land = {name: (h[r == _region(atoll, "island")] > 0.0).mean() for name, (h, r) in stages.items()}
    # A fringing reef hugs the shore: its lagoon is a narrow band, far smaller than a barrier reef's.
    assert lagoon["fringing_reef"] < 0.35 * lagoon["barrier_reef"]
    # Fringing and barrier reefs surround land; an atoll's volcano is under the water.
    assert land["fringing_reef"] == 1.0 and land["barrier_reef"] == 1.0
    h, r = stages["atoll"]
    assert h.max() < 0.0
    # The atoll's reef crest stands above its central lagoon.
    crest, lagoon_depth = h[r == _region(atoll, "reef_crest")].mean(), h[r == _region(atoll, "lagoon")].mean()
    assert crest - lagoon_depth > 3.0
    # The sidebar took each preset's subsidence.
    assert bpy.context.scene.atoll.subsidence == pytest.approx(0.2)


def test_a_preset_redraws_the_sketch_in_its_own_space(sketch_object, atoll):
    obj = sketch_object
    obj.location = (500.0, 250.0, 0.0)
    obj.rotation_euler = (0.0, 0.0, math.radians(40.0))
    bpy.context.view_layer.update()
    assert bpy.ops.atoll.apply_island_preset(preset="atoll") == {"FINISHED"}
    want = atoll.island_presets.island_preset("atoll", atoll.default_scene())["island"]
    local = sketch.read_sketch_local(obj)
    for got, ring in zip(local["rings"], want["rings"], strict=True):
        np.testing.assert_allclose(got["points"], ring["points"], atol=1e-2)
    # Read in the world, the island sits at the sketch and turns with it; the profile is the preset's.
    scene = sketch.scene_from_sketch(obj, {}, atoll.default_scene())
    a = math.radians(40.0)
    turn = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    np.testing.assert_allclose(
        scene["island"]["rings"][4]["points"], np.asarray(want["rings"][4]["points"]) @ turn.T + [500.0, 250.0], atol=1e-2
    )
    np.testing.assert_allclose(scene["island"]["profile"]["points"], want["profile"]["points"], atol=1e-2)


def test_a_preset_without_a_sketch_creates_one(atoll):
    assert sketch.SKETCH_NAME not in bpy.data.objects
    assert bpy.ops.atoll.apply_island_preset(preset="fringing_reef") == {"FINISHED"}
    obj = bpy.data.objects[sketch.SKETCH_NAME]
    want = atoll.island_presets.island_preset("fringing_reef", atoll.default_scene())["island"]
    np.testing.assert_allclose(sketch.read_sketch(obj)["rings"][0]["points"], want["rings"][0]["points"], atol=1e-2)


def test_save_apply_and_remove_the_artists_own_preset(sketch_object, atoll, preset_folder):
    obj = sketch_object
    p = positions(obj, "lagoon")
    p[:, :2] *= 1.08
    set_positions(obj, "lagoon", p)
    bpy.context.scene.atoll.lagoon_depth = 11.0
    drawn = sketch.read_sketch(obj)
    assert bpy.ops.atoll.save_island_preset(name="Wide lagoon") == {"FINISHED"}
    saved = json.loads((preset_folder / "Wide lagoon.json").read_text())
    assert saved["format"] == "atoll-island-preset" and saved["island"]["coral"]["lagoon_depth"] == 11.0

    assert bpy.ops.atoll.apply_island_preset(preset="atoll") == {"FINISHED"}
    assert bpy.context.scene.atoll.lagoon_depth == pytest.approx(9.0)
    assert bpy.ops.atoll.apply_island_preset(preset="file:Wide lagoon") == {"FINISHED"}
    back = sketch.read_sketch(obj)
    for got, want in zip(back["rings"], drawn["rings"], strict=True):
        np.testing.assert_allclose(got["points"], want["points"], atol=1e-2)
    assert bpy.context.scene.atoll.lagoon_depth == pytest.approx(11.0)

    assert bpy.ops.atoll.remove_island_preset(preset="Wide lagoon") == {"FINISHED"}
    assert not (preset_folder / "Wide lagoon.json").exists()


def test_bad_names_and_broken_preset_files_change_nothing(sketch_object, atoll, preset_folder):
    with pytest.raises(RuntimeError, match="Preset name '../x'"):
        bpy.ops.atoll.save_island_preset(name="../x")
    preset_folder.mkdir(parents=True, exist_ok=True)
    broken = {
        "not json": "{ rings",
        "no format": json.dumps({"island": {}}),
        "crossing": None,  # rings that the engine refuses
    }
    scene = atoll.island_presets.island_preset("barrier_reef", atoll.default_scene())
    scene["island"]["rings"][1]["points"] = scene["island"]["rings"][3]["points"]
    broken["crossing"] = json.dumps({"format": "atoll-island-preset", "version": 1, "island": scene["island"]})
    for name, text in broken.items():
        (preset_folder / f"{name}.json").write_text(text)
    for name, message in (("not json", "not JSON"), ("no format", "not an Atoll island preset"), ("crossing", "beach")):
        before = snapshot()
        strokes = positions(sketch_object, "beach").copy()
        with pytest.raises(RuntimeError, match=f"Cannot apply the preset: .*{message}"):
            bpy.ops.atoll.apply_island_preset(preset=f"file:{name}")
        assert snapshot() == before
        np.testing.assert_array_equal(positions(sketch_object, "beach"), strokes)


def test_each_menu_keeps_its_own_items(atoll):
    """Blender keeps no reference to a dynamic enum's strings: drawing the remove menu must not
    replace the items the preset menu returned."""
    from addon.ui import island_presets

    presets = island_presets._preset_items(None, bpy.context)
    saved = island_presets._user_preset_items(None, bpy.context)
    assert [item[0] for item in presets][:3] == ["fringing_reef", "barrier_reef", "atoll"]
    assert saved is not presets and saved[0][0] == ""
