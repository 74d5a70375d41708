"""Registration, manifest, preferences, panels and the smaller pieces of the add-on."""

import os
import tomllib

import bpy
import numpy as np
import pytest
from gp_tools import LayoutRecorder, mesh_attribute, positions, set_positions

import addon
from addon import scene_build, sketch
from addon.ui import ops, panel, pref, props

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_manifest_is_a_valid_extension_manifest():
    with open(os.path.join(ROOT, "blender_manifest.toml"), "rb") as stream:
        manifest = tomllib.load(stream)
    assert manifest["schema_version"] == "1.0.0"
    assert manifest["id"] == "atoll" and manifest["version"] == "0.1.0" and manifest["name"] == "Atoll"
    assert manifest["type"] == "add-on"
    assert not manifest["tagline"].endswith((".", "!", "?"))
    assert len(manifest["tagline"]) <= 64
    assert manifest["blender_version_min"] == "4.5.0"
    assert manifest["license"] == ["SPDX:GPL-3.0-or-later"]
    assert manifest["platforms"] == ["linux-x64"]
    assert manifest["wheels"] == [
        "./wheels/atoll-0.1.0-cp311-cp311-manylinux_2_35_x86_64.whl"
    ]  # auditwheel's tag (docs/install.md)
    assert "EXR" in manifest["permissions"]["files"]
    assert addon.bl_info["version"] == tuple(int(v) for v in manifest["version"].split("."))


def test_register_and_unregister_round_trip():
    addon.unregister()
    assert not hasattr(bpy.types.Scene, "atoll")
    assert not ops.ATOLL_OT_island_from_sketch.is_registered
    assert not panel.ATOLL_PT_island.is_registered
    addon.register()
    assert ops.ATOLL_OT_island_from_sketch.is_registered
    assert hasattr(bpy.context.scene, "atoll")
    assert bpy.ops.atoll.new_island_sketch.poll()


def test_addon_imports_the_engine_by_absolute_name():
    from addon import engine

    module = engine.get()
    assert module.__name__ == "atoll"
    assert not module.__name__.startswith(addon.__name__)


def test_preferences_are_missing_when_registered_directly():
    assert pref.ADDON_PACKAGE == "addon"
    assert pref.AtollPreferences.bl_idname == "addon"
    assert pref.get_preferences() is None
    assert pref.export_directory() == "//atoll_export"
    assert pref.use_worker_process() is False


def _draw(panel_class, context):
    log = []
    fake = type("FakePanel", (), {"layout": LayoutRecorder(log), "section": getattr(panel_class, "section", "")})()
    panel_class.draw(fake, context)
    return log


def test_panels_draw_the_buttons_parameters_and_stats(sketch_object):
    assert bpy.ops.atoll.island_from_sketch(resolution=32) == {"FINISHED"}
    log = _draw(panel.ATOLL_PT_island, bpy.context)
    assert ("operator", "atoll.new_island_sketch") in log
    assert ("operator", "atoll.island_from_sketch") in log
    assert ("prop", "resolution") in log and ("prop", "water_level") in log
    assert any(kind == "label" and text.startswith("Last: 32×32") for kind, text in log)
    drawn = {name for kind, name in log if kind == "prop"}
    for sub in (panel.ATOLL_PT_coral, panel.ATOLL_PT_wind, panel.ATOLL_PT_resistance):
        assert sub.bl_parent_id == panel.ATOLL_PT_island.bl_idname
        drawn |= {name for kind, name in _draw(sub, bpy.context) if kind == "prop"}
    assert drawn == set(props.PARAMETER_NAMES) | {"vertical_exaggeration"}, "every parameter is in the sidebar"
    assert panel.ATOLL_PT_island.bl_category == "Atoll"
    assert panel.ATOLL_PT_island.bl_region_type == "UI"


def test_panel_explains_a_missing_engine(monkeypatch):
    from addon import engine

    monkeypatch.setattr(engine, "_atoll", None)
    monkeypatch.setattr(engine, "_import_error", "ImportError: libopenvdb.so.10: cannot open shared object")
    log = _draw(panel.ATOLL_PT_island, bpy.context)
    text = " ".join(t for kind, t in log if kind == "label")
    assert "not installed" in text and "libopenvdb" in text


def test_redo_panel_shows_every_parameter():
    log = []
    fake = type("FakeOperator", (), {"layout": LayoutRecorder(log)})()
    for name in props.PARAMETER_NAMES:
        setattr(fake, name, None)
    fake.bl_rna = bpy.ops.atoll.island_from_sketch.get_rna_type()
    ops.ATOLL_OT_island_from_sketch.draw(fake, bpy.context)
    assert {name for kind, name in log if kind == "prop"} == set(props.PARAMETER_NAMES) | {"reapply_erosions"}


def test_operator_and_sidebar_share_the_parameters():
    operator_props = bpy.ops.atoll.island_from_sketch.get_rna_type().properties
    settings_props = props.AtollSettings.bl_rna.properties
    for name in props.PARAMETER_NAMES:
        a, b = operator_props[name], settings_props[name]
        assert (a.type, a.subtype, a.name) == (b.type, b.subtype, b.name), name
        assert a.default == b.default, name
    assert operator_props["resolution"].hard_min == 16 and operator_props["resolution"].hard_max == 4096
    assert operator_props["resolution"].default == 256
    assert operator_props["size"].default == 0.0 and operator_props["size"].subtype == "DISTANCE"
    assert operator_props["subsidence"].hard_min == 0.0 and operator_props["subsidence"].hard_max == 1.0


def test_defaults_come_from_the_engine(atoll):
    defaults = props.scene_defaults()
    island = atoll.default_scene()["island"]
    assert defaults["subsidence"] == island["subsidence"]
    assert defaults["photic_depth"] == island["coral"]["photic_depth"]
    assert defaults["resistance_fore_reef"] == island["resistance"]["fore_reef"]
    assert defaults["wind_strength"] == island["wind"][0]["strength"]
    assert defaults["resolution"] == 256, "Blender's default resolution (docs/parameters.md)"
    assert set(defaults) == set(props.PARAMETER_NAMES)
    assert tuple(k for k, _ in props.RESISTANCE_REGIONS) == tuple(atoll.RESISTANCE_BANDS)
    # the properties are defined (at registration, without the engine) with these very values
    assert defaults == props.ISLAND_DEFAULTS
    registered = props.AtollSettings.bl_rna.properties
    for name in props.PARAMETER_NAMES:
        assert registered[name].default == pytest.approx(defaults[name]), name


def test_corals_can_be_switched_off(sketch_object):
    with_corals = bpy.ops.atoll.island_from_sketch(resolution=48)
    assert with_corals == {"FINISHED"}
    coral_on = mesh_attribute(bpy.data.objects[scene_build.ISLAND_NAME].data, "coral", np.float32)
    assert bpy.ops.atoll.island_from_sketch(resolution=48, use_corals=False) == {"FINISHED"}
    island_obj = bpy.data.objects[scene_build.ISLAND_NAME]
    coral_off = mesh_attribute(island_obj.data, "coral", np.float32)
    assert coral_on.max() > 0.0 and coral_off.max() == 0.0
    assert scene_build.stored_scene(island_obj)["island"]["coral"]["enabled"] is False


def test_a_profile_drawn_inwards_reads_the_same(sketch_object, atoll):
    forward = sketch.scene_from_sketch(sketch_object, {}, atoll.default_scene())
    d = sketch_object.data.layers["profile"].frames[0].drawing
    set_positions(sketch_object, "profile", positions(sketch_object, "profile")[::-1])
    d.tag_positions_changed()
    backward = sketch.scene_from_sketch(sketch_object, {}, atoll.default_scene())
    np.testing.assert_allclose(backward["island"]["profile"]["points"], forward["island"]["profile"]["points"])


def test_engine_errors_are_attributed_to_layers(atoll):
    """From the error's path, not its message: the engine's own error and one built in Python."""
    explain = atoll.sketch.explain_scene_error
    error = atoll.scene.scene_error
    assert (
        explain(error("island.rings[3] ('reef')", "ring crosses ring 'lagoon'"))
        == "Layer 'reef' (island.rings[3]): ring crosses ring 'lagoon'"
    )
    assert explain(error("island.rings[1].points[4]", "not finite")).startswith("Layer 'beach' (island.rings[1].points[4]):")
    assert explain(error("island.profile.points[2]", "goes backwards")).startswith("Layer 'profile' (island.profile.points[2]):")
    assert explain(error("island.wind[1].width", "must be > 0")).startswith("Layer 'wind', stroke 1 (island.wind[1].width):")
    assert explain(error("island.subsidence", "must be in [0, 1]")) == "island.subsidence: must be in [0, 1]"
    # a message that only looks like a path is not read
    assert explain(ValueError("island.rings[3]: x")) == "island.rings[3]: x"
    scene = atoll.default_scene()
    scene["island"]["wind"][0]["width"] = -1.0
    with pytest.raises(atoll.SceneError) as raised:
        atoll.validate_scene(scene)
    assert raised.value.path == "island.wind[0].width" and explain(raised.value).startswith(
        "Layer 'wind', stroke 0 (island.wind[0].width): "
    )


def test_the_worker_process_gives_the_same_island(sketch_object):
    values = props.parameter_values(bpy.context.scene.atoll)
    values["resolution"] = 40
    local = ops.plan_island(bpy.context, values)
    remote = ops.plan_island(bpy.context, values, use_worker=True)
    assert local.scene == remote.scene
    for name in ("height", "region", "coral", "xtilde"):
        np.testing.assert_array_equal(local.prepared.attributes[name], remote.prepared.attributes[name])


def test_the_worker_process_reports_bad_input(sketch_object):
    set_positions(sketch_object, "island", positions(sketch_object, "island") + [1e5, 0.0, 0.0])
    values = props.parameter_values(bpy.context.scene.atoll)
    values["resolution"] = 32
    with pytest.raises(ops.AtollInputError, match="Layer 'beach'"):
        ops.plan_island(bpy.context, values, use_worker=True)


def test_every_quantity_in_the_sidebar_shows_its_unit():
    """A float whose description gives a unit shows it: through Blender's units (lengths, speeds,
    times), in its name, or in the label the panel draws it with."""
    import re

    from addon.ui import layout

    shown_by = {"DISTANCE": "m", "XYZ_LENGTH": "m", "TIME_ABSOLUTE": "s"}
    missing = []
    scene = bpy.context.scene
    event = scene.atoll_ecosystem.events.add()
    for group in (scene.atoll, scene.atoll_erosion, scene.atoll_ecosystem, event):
        for prop in group.bl_rna.properties:
            if prop.type != "FLOAT":
                continue
            units = re.findall(r"\((m|s|kg/m³|°C|m/s|1/m)\)", prop.description)
            if not units:
                continue
            labels = layout.EVENT_FIELD_LABELS.get(prop.identifier, "")
            labels = " ".join(labels.values()) if isinstance(labels, dict) else labels
            shown = prop.unit != "NONE" or prop.subtype in shown_by or "(" in prop.name or "(" in labels
            if not shown:
                missing.append(f"{type(group).__name__}.{prop.identifier} ({units[0]})")
    assert not missing, missing
