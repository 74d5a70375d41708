"""Grow Ecosystem: the operator against atoll.run_ecosystem on the same heights, the objects per
type, the terrain's attributes, replacing a run, bad definitions, the modal job, undo."""

import json
import time
import types

import bpy
import numpy as np
import pytest
from gp_tools import FakeWindowManager, LayoutRecorder, event, mesh_attribute, world_vertices
from gp_tools import activate as _activate

from addon import ecosystem_build, ecosystem_inputs, scene_build
from addon.ui import ops, panel, props

RUN = {"iterations": 3, "spawns_per_type": 2}


@pytest.fixture
def island(sketch_object):
    """A 32² Atoll island, active: its grid is the terrain the run samples one to one."""
    assert bpy.ops.atoll.island_from_sketch(resolution=32) == {"FINISHED"}
    return _activate(bpy.data.objects[scene_build.ISLAND_NAME])


def _grid_of(obj):
    """The island's heights, origin and cell size, read here from its vertices (32 x 32)."""
    v = world_vertices(obj).reshape(32, 32, 3)
    origin = (float(v[0, 0, 0]), float(v[0, 0, 1]))
    cell = (float(v[0, 1, 0] - v[0, 0, 0]), float(v[1, 0, 1] - v[0, 0, 1]))
    return v[:, :, 2].astype(np.float32), origin, cell


def _api_run(atoll, obj, **changes):
    height, origin, cell = _grid_of(obj)
    section = {"definitions": "default", "water_level": 0.0, "iterations": 3, "spawns_per_type": 2, "iteration_time": 1.0}
    section.update(changes)
    return atoll.run_ecosystem({"ecosystem": section}, height=height, origin=origin, cell_size=cell), cell


def _collection_objects():
    """The objects of the run by the type they show (not the currents' arrows)."""
    collection = bpy.data.collections.get(ecosystem_build.COLLECTION_NAME)
    if collection is None:
        return {}
    return {obj[ecosystem_build.TYPE_PROPERTY]: obj for obj in collection.objects if ecosystem_build.TYPE_PROPERTY in obj}


def _skeleton_points(obj):
    """Per object of one Blender object: its (n, 3) world points, in the order of the ids."""
    if obj.type == "MESH":
        return [p[None, :] for p in world_vertices(obj)]
    return [np.array([tuple(p.co)[:3] for p in spline.points]) for spline in obj.data.splines]


def _snapshot():
    """What a failed or cancelled run must leave exactly as it was."""
    data = bpy.data
    kinds = ("objects", "meshes", "curves", "materials", "collections")
    state = {kind: sorted(b.name for b in getattr(data, kind)) for kind in kinds}
    state["attributes"] = {m.name: sorted(a.name for a in m.attributes) for m in data.meshes}
    state["summary"] = bpy.context.scene.atoll_ecosystem.last_summary
    return state


def test_the_operator_grows_what_the_api_grows_on_the_same_heights(island, atoll):
    assert bpy.ops.atoll.grow_ecosystem(**RUN) == {"FINISHED"}
    result, cell = _api_run(atoll, island)
    by_type = {}
    for item in result.objects:
        by_type.setdefault(item["type"], []).append(item)
    made = _collection_objects()
    assert set(made) == set(by_type), "one object per type that appeared"
    assert len(by_type) >= 2
    for name, items in by_type.items():
        obj = made[name]
        skeleton = items[0]["skeleton"]
        assert obj[ecosystem_build.SKELETON_PROPERTY] == skeleton
        assert obj.type == ("MESH" if skeleton == "point" else "CURVE")
        assert list(obj[ecosystem_build.IDS_PROPERTY]) == [o["id"] for o in items]
        np.testing.assert_allclose(list(obj[ecosystem_build.AGES_PROPERTY]), [o["age"] for o in items], rtol=1e-6)
        np.testing.assert_allclose(list(obj[ecosystem_build.FITNESS_PROPERTY]), [o["fitness"] for o in items], atol=1e-3)
        points = _skeleton_points(obj)
        assert len(points) == len(items)
        for drawn, item in zip(points, items, strict=True):
            assert drawn.shape == (len(item["points"]), 3)
            assert np.abs(drawn[:, :2] - np.asarray(item["points"])).max() <= min(cell)
        if skeleton == "point":
            np.testing.assert_array_equal(mesh_attribute(obj.data, "eco_id", np.int32), [o["id"] for o in items])
        else:
            assert not any(spline.use_cyclic_u for spline in obj.data.splines), "curves are open"
        material = obj.active_material
        assert material.name == ecosystem_build.MATERIAL_PREFIX + name
        np.testing.assert_allclose(material.diffuse_color[:3], result.type_colors[name], atol=1e-6)
    assert bpy.context.scene.atoll_ecosystem.last_summary.startswith("3 iterations: ")


def test_the_terrain_carries_the_fields_of_the_run(island, atoll):
    assert bpy.ops.atoll.grow_ecosystem(**RUN) == {"FINISHED"}
    result, _cell = _api_run(atoll, island)
    mesh = bpy.data.objects[scene_build.ISLAND_NAME].data
    for name in atoll.default_definitions()["materials"]:
        values = mesh_attribute(mesh, f"eco_{name}", np.float32)
        assert np.isfinite(values).all()
        np.testing.assert_allclose(values, result.materials[name].ravel(), rtol=1e-5, atol=1e-7)  # one to one
    current = mesh.attributes["eco_current"]
    assert (current.data_type, current.domain) == ("FLOAT_VECTOR", "POINT")
    flat = np.zeros(len(current.data) * 3, dtype=np.float32)
    current.data.foreach_get("vector", flat)
    np.testing.assert_allclose(flat.reshape(-1, 3)[:, :2], result.currents.reshape(-1, 2), atol=1e-4)
    assert mesh.name == scene_build.ISLAND_NAME, "the terrain keeps its mesh's name"


def test_a_second_run_replaces_the_first(island):
    """Without Continue a run starts afresh and replaces the previous one (Continue: test_10)."""
    fresh = dict(RUN, continue_run=False)
    assert bpy.ops.atoll.grow_ecosystem(**fresh) == {"FINISHED"}
    counts = {kind: len(getattr(bpy.data, kind)) for kind in ("objects", "meshes", "curves", "materials", "collections")}
    first = {name: len(list(obj[ecosystem_build.IDS_PROPERTY])) for name, obj in _collection_objects().items()}
    _activate(island)
    assert bpy.ops.atoll.grow_ecosystem(**fresh) == {"FINISHED"}
    assert {kind: len(getattr(bpy.data, kind)) for kind in counts} == counts
    assert {name: len(list(obj[ecosystem_build.IDS_PROPERTY])) for name, obj in _collection_objects().items()} == first
    _activate(island)
    assert bpy.ops.atoll.grow_ecosystem(iterations=1, spawns_per_type=1, continue_run=False) == {"FINISHED"}
    assert sum(len(list(o[ecosystem_build.IDS_PROPERTY])) for o in _collection_objects().values()) < sum(first.values())
    assert len([c for c in bpy.data.collections if c.name.startswith(ecosystem_build.COLLECTION_NAME)]) == 1
    assert all(m.users > 0 for m in bpy.data.meshes), "orphan meshes accumulate"


def _definitions_file(tmp_path, types_):
    path = tmp_path / "pools.json"
    path.write_text(json.dumps({"schema": "atoll.ecosystem-definitions", "version": 1, "materials": {}, "types": types_}))
    return str(path)


def test_a_bad_definitions_path_is_reported_and_changes_nothing(island, tmp_path):
    assert bpy.ops.atoll.grow_ecosystem(**RUN) == {"FINISHED"}
    _activate(island)
    before = _snapshot()
    with pytest.raises(RuntimeError, match="Definitions File '.*missing.json': there is no such file"):
        bpy.ops.atoll.grow_ecosystem(definitions_source="FILE", definitions_path=str(tmp_path / "missing.json"), **RUN)
    assert _snapshot() == before
    with pytest.raises(RuntimeError, match="Definitions File: choose"):
        bpy.ops.atoll.grow_ecosystem(definitions_source="FILE", **RUN)
    # a file whose expression the engine refuses: the error names the field, after the run
    path = _definitions_file(tmp_path, {"pool": {"skeleton": "region", "fitness": "depht", "target_area": 1e5}})
    with pytest.raises(RuntimeError, match=r"ecosystem\.definitions\.types\.pool\.fitness: column 1"):
        bpy.ops.atoll.grow_ecosystem(definitions_source="FILE", definitions_path=path, **RUN)
    assert _snapshot() == before


def test_regions_from_a_definitions_file_are_closed_splines(island, tmp_path):
    path = _definitions_file(tmp_path, {"pool": {"skeleton": "region", "fitness": "gauss(depth, 20, 40)", "target_area": 2e5}})
    assert bpy.ops.atoll.grow_ecosystem(definitions_source="FILE", definitions_path=path, **RUN) == {"FINISHED"}
    made = _collection_objects()
    assert set(made) == {"pool"}
    pools = made["pool"]
    assert pools.type == "CURVE" and len(pools.data.splines) >= 1
    assert all(spline.use_cyclic_u and len(spline.points) >= 3 for spline in pools.data.splines)


def test_a_mesh_that_is_not_a_grid_gets_its_fields_sampled(atoll):
    """A cone (not a grid): the run samples it from above; its vertices get bilinear samples."""
    bpy.ops.mesh.primitive_cone_add(vertices=32, radius1=60.0, depth=14.0, location=(0.0, 0.0, -7.0))
    cone = _activate(bpy.context.active_object)
    assert bpy.ops.atoll.grow_ecosystem(resolution=48, **RUN) == {"FINISHED"}
    mesh = cone.data
    for name in atoll.default_definitions()["materials"]:
        values = mesh_attribute(mesh, f"eco_{name}", np.float32)
        assert len(values) == len(mesh.vertices) and np.isfinite(values).all()
    assert mesh.attributes["eco_current"].data_type == "FLOAT_VECTOR"
    corals = _collection_objects()["coral_polyp"]
    z = world_vertices(corals)[:, 2]
    assert ((z > -14.1) & (z < 0.1)).all(), "the points lie on the cone"


def test_the_operator_is_one_undo_step(island):
    assert {"REGISTER", "UNDO"} <= ops.ATOLL_OT_grow_ecosystem.bl_options
    bpy.ops.ed.undo_push(message="before the ecosystem")
    assert bpy.ops.atoll.grow_ecosystem(**RUN) == {"FINISHED"}
    assert bpy.data.collections.get(ecosystem_build.COLLECTION_NAME) is not None
    # the step Blender pushes when an UNDO operator finishes in a window (the bpy module does not)
    bpy.ops.ed.undo_push(message=ops.ATOLL_OT_grow_ecosystem.bl_label)
    bpy.ops.ed.undo()
    assert bpy.data.collections.get(ecosystem_build.COLLECTION_NAME) is None
    assert not any(o.name.startswith(ecosystem_build.OBJECT_PREFIX) for o in bpy.data.objects)
    terrain = bpy.data.objects[scene_build.ISLAND_NAME].data
    assert not any(a.name.startswith("eco_") for a in terrain.attributes)


class _FakeOperator(types.SimpleNamespace):
    """The operator's own methods on a stand-in instance (bpy.ops runs no modal, raises on errors)."""

    _sync_from_scene = ops.ATOLL_OT_grow_ecosystem._sync_from_scene
    _plan_or_report = ops.ATOLL_OT_grow_ecosystem._plan_or_report
    _end_modal = ops.ATOLL_OT_grow_ecosystem._end_modal
    _begin_modal = ops.ATOLL_OT_grow_ecosystem._begin_modal
    invoke = ops.ATOLL_OT_grow_ecosystem.invoke
    modal = ops.ATOLL_OT_grow_ecosystem.modal
    finish = ops.ATOLL_OT_grow_ecosystem.finish

    def __init__(self, **values):
        super().__init__(reports=[], _timer=None, **props.ecosystem_values(bpy.context.scene.atoll_ecosystem))
        self.__dict__.update(values)
        self.properties = types.SimpleNamespace(is_property_set=lambda name: name in values)

    def report(self, kind, message):
        self.reports.append((kind, message))


def _window_context(obj):
    status = []
    context = types.SimpleNamespace(
        window=object(),
        window_manager=FakeWindowManager(),
        scene=bpy.context.scene,
        active_object=obj,
        view_layer=bpy.context.view_layer,
        selected_objects=[obj],
        evaluated_depsgraph_get=bpy.context.evaluated_depsgraph_get,
        workspace=types.SimpleNamespace(status_text_set=status.append),
    )
    return context, status


def test_invoke_runs_the_job_modally_and_esc_cancels(island, monkeypatch, atoll):
    monkeypatch.setattr(ops, "has_event_loop", lambda context: True)
    context, status = _window_context(island)
    before = _snapshot()
    fake = _FakeOperator(iterations=10000, spawns_per_type=5)
    assert fake.invoke(context, event("NOTHING")) == {"RUNNING_MODAL"}
    assert context.window_manager.handlers == [fake]
    assert status == ["Atoll: growing the ecosystem… 0 % (Esc to cancel)"]
    assert fake.modal(context, event("MOUSEMOVE")) == {"PASS_THROUGH"}
    assert fake.modal(context, event("TIMER")) == {"RUNNING_MODAL"}
    time.sleep(0.2)
    assert not fake._job.done
    start = time.monotonic()
    assert fake.modal(context, event("ESC", "PRESS")) == {"CANCELLED"}
    assert time.monotonic() - start < 0.2, "Esc blocks the UI"
    assert fake.reports == [({"INFO"}, "Ecosystem cancelled")]
    assert status[-1] is None
    assert fake._job.wait(60.0) and fake._job.cancelled
    assert atoll.jobs.running_jobs() == []
    assert _snapshot() == before

    # a short run: the timer sees it done, and only then is the file written
    fake = _FakeOperator(**RUN)
    assert fake.invoke(context, event("NOTHING")) == {"RUNNING_MODAL"}
    assert fake._job.wait(60.0)
    assert _snapshot() == before
    assert fake.modal(context, event("TIMER")) == {"FINISHED"}
    assert status[-1] is None and _collection_objects()


def test_the_panel_draws_the_ecosystem(island):
    assert bpy.ops.atoll.grow_ecosystem(**RUN) == {"FINISHED"}
    log = []
    fake = type("FakePanel", (), {"layout": LayoutRecorder(log)})()
    panel.ATOLL_PT_ecosystem.draw(fake, bpy.context)
    assert ("operator", "atoll.grow_ecosystem") in log
    drawn = {name for kind, name in log if kind == "prop"}
    assert {"definitions_source", "iterations", "spawns_per_type", "iteration_time", "water_level"} <= drawn
    assert "definitions_path" not in drawn
    assert any(kind == "label" and text.startswith("3 iterations") for kind, text in log)
    bpy.context.scene.atoll_ecosystem.definitions_source = "FILE"
    log.clear()
    panel.ATOLL_PT_ecosystem.draw(fake, bpy.context)
    assert ("prop", "definitions_path") in log
    assert panel.ATOLL_PT_ecosystem.bl_parent_id == panel.ATOLL_PT_island.bl_idname


def test_the_water_level_comes_from_the_island(sketch_object):
    bpy.context.scene.atoll.water_level = -2.0
    assert bpy.ops.atoll.island_from_sketch(resolution=24) == {"FINISHED"}
    island = _activate(bpy.data.objects[scene_build.ISLAND_NAME])
    plan = ecosystem_inputs.plan_ecosystem(bpy.context, island, props.ecosystem_values(bpy.context.scene.atoll_ecosystem))
    assert plan.scene["ecosystem"]["water_level"] == pytest.approx(-2.0)
    values = dict(props.ecosystem_values(bpy.context.scene.atoll_ecosystem), use_island_water_level=False, water_level=3.0)
    assert ecosystem_inputs.plan_ecosystem(bpy.context, island, values).water_level == pytest.approx(3.0)
