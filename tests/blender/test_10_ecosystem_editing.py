"""The artist's ecosystem workflow in Blender: Continue from the edited objects, current strokes, the
fitness mask, geomorphic events, the currents' arrows, Show Materials and the worker process. Each
test runs the operator and checks the scene it leaves (docs/ecosystem-addon.md)."""

import json
import math
import types

import bmesh
import bpy
import numpy as np
import pytest
from gp_tools import LayoutRecorder, mesh_attribute, world_vertices
from gp_tools import activate as _activate

from addon import ecosystem_build, ecosystem_inputs, scene_build, sketch
from addon.ui import layout, ops, panel, props

RUN = {"iterations": 3, "spawns_per_type": 2}
FRESH = dict(RUN, continue_run=False)


@pytest.fixture
def island(sketch_object):
    """A 32² Atoll island (about 4.9 km across, 158 m cells), active."""
    assert bpy.ops.atoll.island_from_sketch(resolution=32) == {"FINISHED"}
    return _activate(bpy.data.objects[scene_build.ISLAND_NAME])


def _objects():
    """The run's objects by the type they show."""
    collection = bpy.data.collections.get(ecosystem_build.COLLECTION_NAME)
    if collection is None:
        return {}
    return {o[ecosystem_build.TYPE_PROPERTY]: o for o in collection.objects if ecosystem_build.TYPE_PROPERTY in o}


def _points(obj):
    """World XY of a points mesh's vertices, (n, 2)."""
    return world_vertices(obj)[:, :2]


def _splines(obj):
    """World XY of each spline of a curve object."""
    m = np.array(obj.matrix_world)
    out = []
    for spline in obj.data.splines:
        co = np.array([tuple(p.co)[:3] for p in spline.points], dtype=np.float64)
        out.append((co @ m[:3, :3].T + m[:3, 3])[:, :2])
    return out


def _section():
    collection = bpy.data.collections[ecosystem_build.COLLECTION_NAME]
    return json.loads(collection[ecosystem_build.RUN_PROPERTY])["ecosystem"]


def _snapshot():
    """What a refused run must leave exactly as it was."""
    data = bpy.data
    kinds = ("objects", "meshes", "curves", "materials", "collections")
    state = {kind: sorted(b.name for b in getattr(data, kind)) for kind in kinds}
    state["attributes"] = {m.name: sorted(a.name for a in m.attributes) for m in data.meshes}
    state["vertices"] = {o.name: world_vertices(o).round(3).tolist() for o in data.objects if o.type == "MESH"}
    collection = data.collections.get(ecosystem_build.COLLECTION_NAME)
    state["run"] = (
        None if collection is None else (collection.get(ecosystem_build.RUN_PROPERTY), collection.get("atoll_ecosystem_time"))
    )
    state["summary"] = bpy.context.scene.atoll_ecosystem.last_summary
    return state


def _refused(island, pattern, **kwargs):
    """Grow Ecosystem on *island* is refused with a message matching *pattern*; nothing changes."""
    _activate(island)
    before = _snapshot()
    with pytest.raises(RuntimeError, match=pattern):
        bpy.ops.atoll.grow_ecosystem(**{**RUN, **kwargs})
    assert _snapshot() == before


def _edit_points(obj, move=None, delete=()):
    """Move vertex ``move[0]`` of a points mesh to world XY ``move[1]`` and delete the vertices *delete*."""
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    bm.verts.ensure_lookup_table()
    if move is not None:
        index, (x, y) = move
        bm.verts[index].co.x, bm.verts[index].co.y = x, y
    for vertex in [bm.verts[k] for k in delete]:
        bm.verts.remove(vertex)
    bm.to_mesh(obj.data)
    bm.free()
    obj.data.update()


def _set_forced(mesh, index):
    values = mesh_attribute(mesh, ecosystem_build.FORCED_ATTRIBUTE, bool)
    values[index] = True
    mesh.attributes[ecosystem_build.FORCED_ATTRIBUTE].data.foreach_set("value", values)


# --------------------------------------------------------------------------------------
# 1. Continue
# --------------------------------------------------------------------------------------


def test_continue_goes_on_from_the_moved_and_deleted_points(island):
    assert bpy.ops.atoll.grow_ecosystem(**FRESH) == {"FINISHED"}
    polyps = _objects()["coral_polyp"]
    before_xy = _points(polyps)
    before_ages = mesh_attribute(polyps.data, "eco_age", np.float32)
    assert len(before_xy) >= 4
    end = bpy.data.collections[ecosystem_build.COLLECTION_NAME][ecosystem_build.TIME_PROPERTY]
    assert end == pytest.approx(3.0)
    # the artist forces polyp 0 and drags it far away (onto deep water), and deletes polyp 1
    target = (-2000.0, 2000.0)  # deep water, far from the corals
    assert np.hypot(*(before_xy - target).T).min() > 500.0
    _set_forced(polyps.data, 0)
    _edit_points(polyps, move=(0, target), delete=(1,))
    deleted = before_xy[1]
    kept_ages = np.delete(before_ages, 1)

    _activate(island)
    assert bpy.ops.atoll.grow_ecosystem(iterations=1, spawns_per_type=0) == {"FINISHED"}
    section = _section()
    assert section["start_time"] == pytest.approx(3.0)
    given = [o for o in section["objects"] if o["type"] == "coral_polyp"]
    assert len(given) == len(before_xy) - 1, "the deleted polyp is not passed on"
    assert given[0]["forced"] and given[0]["points"][0] == pytest.approx(target, abs=1e-2)
    assert bpy.data.collections[ecosystem_build.COLLECTION_NAME][ecosystem_build.TIME_PROPERTY] == pytest.approx(4.0)

    polyps = _objects()["coral_polyp"]
    after_xy = _points(polyps)
    after_ages = mesh_attribute(polyps.data, "eco_age", np.float32)
    forced = mesh_attribute(polyps.data, ecosystem_build.FORCED_ATTRIBUTE, bool)
    at_target = np.nonzero(np.hypot(*(after_xy - target).T) < 1e-2)[0]
    assert len(at_target) == 1, "the forced polyp stays where the artist put it"
    assert forced[at_target[0]]
    assert after_ages[at_target[0]] == pytest.approx(before_ages[0] + 1.0), "its age goes on"
    assert len(after_xy) <= len(before_xy) - 1, "no spawns: the deleted polyp does not come back"
    assert np.hypot(*(after_xy - deleted).T).min() > 1.0, "nothing at the deleted polyp's place"
    assert (after_ages >= 1.0).all(), "every polyp is one that went on (no new ones)"
    survivors = sorted(after_ages.tolist())
    assert set(np.round(survivors, 3)) <= set(np.round(kept_ages + 1.0, 3)), "ages continue by one iteration"


def test_continue_goes_on_from_a_reshaped_curve_and_a_deleted_spline(island):
    assert bpy.ops.atoll.grow_ecosystem(**FRESH) == {"FINISHED"}
    arches = _objects()["arch"]
    splines = _splines(arches)
    ages = list(arches[ecosystem_build.AGES_PROPERTY])
    assert len(splines) >= 3
    last = len(splines) - 1
    # force the last arch and move it 300 m north; delete the second one
    arches[ecosystem_build.FORCED_PROPERTY] = [1 if k == last else 0 for k in range(len(splines))]
    moved = splines[last] + np.array([0.0, 300.0])
    for point, (x, y) in zip(arches.data.splines[last].points, moved, strict=True):
        point.co = (x, y, point.co[2], 1.0)
    arches.data.splines.remove(arches.data.splines[1])

    _activate(island)
    assert bpy.ops.atoll.grow_ecosystem(iterations=1, spawns_per_type=0) == {"FINISHED"}
    given = [o for o in _section()["objects"] if o["type"] == "arch"]
    assert len(given) == len(splines) - 1
    # matched back to the spline it was, by place: forced, with its age
    assert [o["forced"] for o in given] == [False] * (len(splines) - 2) + [True]
    assert given[-1]["age"] == pytest.approx(ages[last])
    assert [o["age"] for o in given[:-1]] == pytest.approx([ages[0]] + ages[2:last])
    after = _objects()["arch"]
    shapes = _splines(after)
    assert len(shapes) <= len(splines) - 1
    kept = [k for k, shape in enumerate(shapes) if shape.shape == moved.shape and np.abs(shape - moved).max() < 1e-2]
    assert len(kept) == 1, "the forced arch keeps the shape the artist gave it"
    assert after[ecosystem_build.AGES_PROPERTY][kept[0]] == pytest.approx(ages[last] + 1.0)
    assert after[ecosystem_build.FORCED_PROPERTY][kept[0]] == 1


def test_splines_are_matched_to_the_ones_they_were_in_order_and_by_place():
    stored = np.array([[0.0, 0.0], [100.0, 0.0], [200.0, 0.0], [300.0, 0.0]])
    align = ecosystem_inputs.align
    assert align(stored + 40.0, stored, 1e4) == [0, 1, 2, 3], "as many: in order, however far they moved"
    assert align(stored[[0, 2, 3]] + [0.0, 30.0], stored, 1e4) == [0, 2, 3], "the second was deleted"
    assert align(stored[[1, 2, 3]], stored, 1e4) == [1, 2, 3], "the first was deleted"
    drawn = np.vstack([stored[[0, 1, 3]], [[900.0, 900.0], [950.0, 900.0]]])  # the third deleted, two drawn
    assert align(drawn, stored, 500.0) == [0, 1, 3, None, None]
    assert align(drawn, stored, 1e4) == [0, 1, 2, 3, None], "a large penalty: as many pairs as possible"
    assert align(np.zeros((0, 2)), stored, 1e4) == [] and align(stored, np.zeros((0, 2)), 1e4) == [None] * 4


def test_continue_off_or_another_terrain_starts_afresh(island):
    assert bpy.ops.atoll.grow_ecosystem(**FRESH) == {"FINISHED"}
    values = props.ecosystem_values(bpy.context.scene.atoll_ecosystem)
    plan = ecosystem_inputs.plan_ecosystem(bpy.context, island, values)
    assert len(plan.section["objects"]) == sum(len(list(o[ecosystem_build.IDS_PROPERTY])) for o in _objects().values())
    assert plan.section["start_time"] == pytest.approx(3.0)
    assert {"type", "points", "forced", "age"} == set(plan.section["objects"][0])
    plan = ecosystem_inputs.plan_ecosystem(bpy.context, island, dict(values, continue_run=False))
    assert "objects" not in plan.section and "start_time" not in plan.section
    bpy.ops.mesh.primitive_plane_add(size=200.0)
    other = _activate(bpy.context.active_object)
    plan = ecosystem_inputs.plan_ecosystem(bpy.context, other, values)
    assert "objects" not in plan.section, "another terrain's run is not continued"


def test_edits_continue_cannot_use_are_refused_and_change_nothing(island):
    assert bpy.ops.atoll.grow_ecosystem(**FRESH) == {"FINISHED"}
    polyps = _objects()["coral_polyp"]
    original = world_vertices(polyps)
    _edit_points(polyps, move=(2, (1.0e5, 0.0)))
    _refused(island, r"Continue: 'Eco coral_polyp' vertex 2 lies at \(100000.0, 0.0\) m, outside the terrain")
    polyps.data.vertices.foreach_set("co", original.astype(np.float32).ravel())
    polyps.data.update()
    arches = _objects()["arch"]
    spline = arches.data.splines.new("POLY")  # an arch of one point
    _refused(island, rf"Continue: 'Eco arch' spline {len(arches.data.splines) - 1} has 1 point; a curve needs at least 2")
    arches.data.splines.remove(spline)
    converted = bpy.data.objects.new("Eco arch mesh", bpy.data.meshes.new("Eco arch mesh"))  # the arches as a mesh
    for name in (ecosystem_build.TYPE_PROPERTY, ecosystem_build.SKELETON_PROPERTY):
        converted[name] = arches[name]
    bpy.data.collections[ecosystem_build.COLLECTION_NAME].objects.link(converted)
    _refused(island, r"Continue: 'Eco arch mesh' holds curve skeletons but is a mesh object now")


def test_the_engines_refusal_of_a_continued_object_names_its_spline(island, tmp_path):
    path = tmp_path / "pools.json"
    pool = {"skeleton": "region", "fitness": "gauss(depth, 20, 40)", "target_area": 2e5}
    path.write_text(json.dumps({"schema": "atoll.ecosystem-definitions", "version": 1, "materials": {}, "types": {"pool": pool}}))
    files = {"definitions_source": "FILE", "definitions_path": str(path)}
    assert bpy.ops.atoll.grow_ecosystem(**FRESH, **files) == {"FINISHED"}
    pools = _objects()["pool"]
    bowtie = pools.data.splines.new("POLY")  # a region the artist drew with its outline crossing itself
    bowtie.points.add(3)
    for point, (x, y) in zip(bowtie.points, [(-300, -300), (300, 300), (300, -300), (-300, 300)], strict=True):
        point.co = (x, y, 0.0, 1.0)
    bowtie.use_cyclic_u = True
    index = len(pools.data.splines) - 1
    _refused(island, rf"Continue: 'Eco pool' spline {index}: ecosystem\.objects\[\d+\]\.points: .*crosses itself", **files)


# --------------------------------------------------------------------------------------
# 2. Current strokes
# --------------------------------------------------------------------------------------


def _draw_currents(sketch_object, strokes, name="Currents"):
    """A layer *name* on the sketch with *strokes* (each (n, 2) world XY), drawn at z = 0."""
    layer = sketch_object.data.layers.get(name) or sketch_object.data.layers.new(name)
    if len(layer.frames) == 0:
        layer.frames.new(bpy.context.scene.frame_current)
    drawing = layer.frames[0].drawing
    sketch.write_layer_strokes(
        drawing, [(np.column_stack([s, np.zeros(len(s))]), False) for s in strokes], radius=10.0, material_index=0
    )
    return layer


def _currents(mesh):
    flat = np.zeros(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.attributes[ecosystem_build.CURRENT_ATTRIBUTE].data.foreach_get("vector", flat)
    return flat.reshape(-1, 3)[:, :2]


def test_a_current_stroke_steers_the_currents_along_it(island, sketch_object):
    near = (np.abs(world_vertices(island)[:, 0]) < 100.0) & (np.abs(world_vertices(island)[:, 1]) < 1200.0)
    assert near.sum() >= 10
    assert bpy.ops.atoll.grow_ecosystem(**FRESH) == {"FINISHED"}
    control = _currents(island.data)[near]
    assert "currents" not in _section()

    _draw_currents(sketch_object, [np.array([[0.0, -1500.0], [0.0, 0.0], [0.0, 1500.0]])])
    bpy.context.scene.atoll_ecosystem.current_speed = 3.0
    bpy.context.scene.atoll_ecosystem.current_sigma = 150.0
    _activate(island)
    assert bpy.ops.atoll.grow_ecosystem(**FRESH) == {"FINISHED"}
    strokes = _section()["currents"]["strokes"]
    assert len(strokes) == 1 and strokes[0]["speed"] == pytest.approx(3.0) and strokes[0]["sigma"] == pytest.approx(150.0)
    assert strokes[0]["points"][0] == pytest.approx([0.0, -1500.0], abs=1e-3)
    steered = _currents(island.data)[near]
    speed = np.hypot(steered[:, 0], steered[:, 1])
    assert (steered[:, 1] / speed).mean() > 0.8, "the water runs along the stroke, the way it was drawn"
    assert steered[:, 1].mean() > control[:, 1].mean() + 1.0
    assert speed.mean() > np.hypot(control[:, 0], control[:, 1]).mean() + 1.0, "stronger than without the stroke"
    assert "1 current stroke" in bpy.context.scene.atoll_ecosystem.last_summary


def test_current_strokes_the_run_cannot_use_are_refused(island, sketch_object):
    assert bpy.ops.atoll.grow_ecosystem(**FRESH) == {"FINISHED"}
    assert bpy.ops.atoll.add_currents_layer() == {"FINISHED"}  # an empty 'currents' layer
    _activate(island)
    _refused(island, r"Sketch 'Atoll Sketch': the layer 'currents' has no strokes", continue_run=False)
    _draw_currents(sketch_object, [np.array([[0.0, 0.0]])], name="currents")
    _refused(island, r"Layer 'currents': stroke 0 has 1 point, a flow stroke needs at least 2", continue_run=False)
    _draw_currents(sketch_object, [np.array([[0.0, -900.0], [0.0, 900.0]])], name="currents")
    _refused(island, r"currents.*too narrow for the terrain; widen Stroke Width σ", continue_run=False, current_sigma=0.001)
    _activate(island)
    assert bpy.ops.atoll.grow_ecosystem(use_current_strokes=False, **FRESH) == {"FINISHED"}
    assert "currents" not in _section(), "Current Strokes off: the layer is not read"


# --------------------------------------------------------------------------------------
# 3. The fitness mask
# --------------------------------------------------------------------------------------


def _all_points():
    """Every skeleton point of the run's objects (world XY), by type."""
    out = {}
    for name, obj in _objects().items():
        out[name] = _points(obj) if obj.type == "MESH" else np.concatenate(_splines(obj))
    return out


def _object_mode():
    """Back from the Edit Mode Add Fitness Mask switches to (where Mesh > Set Attribute sets the mask)."""
    assert bpy.context.mode == "EDIT_MESH"
    bpy.ops.object.mode_set(mode="OBJECT")


def test_the_fitness_mask_keeps_objects_off_where_it_is_0(island):
    assert bpy.ops.atoll.add_fitness_mask() == {"FINISHED"}
    _object_mode()
    mask = island.data.attributes[ecosystem_build.MASK_ATTRIBUTE]
    assert (mask.domain, mask.data_type) == ("POINT", "FLOAT")
    np.testing.assert_array_equal(mesh_attribute(island.data, ecosystem_build.MASK_ATTRIBUTE, np.float32), 1.0)
    assert not bpy.ops.atoll.add_fitness_mask.poll(), "one mask per terrain"
    # the artist paints the western half 0
    x = world_vertices(island)[:, 0]
    mask.data.foreach_set("value", np.where(x < 0.0, 0.0, 1.0).astype(np.float32))
    cell = 4885.5 / 31

    _activate(island)
    assert bpy.ops.atoll.grow_ecosystem(use_fitness_mask=False, **FRESH) == {"FINISHED"}
    control = _all_points()
    assert sum(int((p[:, 0] < -cell).sum()) for p in control.values()) > 0, "without the mask objects grow in the west"
    _activate(island)
    assert bpy.ops.atoll.grow_ecosystem(**FRESH) == {"FINISHED"}
    masked = _all_points()
    assert masked, "objects still grow in the east"
    for name, points in masked.items():
        obj = _objects()[name]
        if obj.type == "MESH":
            assert (points[:, 0] >= -cell).all(), f"{name} spawned where the mask is 0"
        else:
            for spline in _splines(obj):
                assert spline.mean(axis=0)[0] >= -cell, f"a {name} spawned where the mask is 0"
    assert ecosystem_build.MASK_ATTRIBUTE in island.data.attributes, "the run keeps the artist's mask"
    assert "fitness mask" in bpy.context.scene.atoll_ecosystem.last_summary


def test_masks_the_run_cannot_use_are_refused(island):
    mesh = island.data
    attribute = mesh.attributes.new(ecosystem_build.MASK_ATTRIBUTE, "FLOAT", "CORNER")
    _refused(island, r"Fitness mask 'eco_mask' of 'Atoll Island' is a FLOAT attribute on the CORNER domain")
    mesh.attributes.remove(attribute)
    attribute = mesh.attributes.new(ecosystem_build.MASK_ATTRIBUTE, "INT", "POINT")
    _refused(island, r"is a INT attribute on the POINT domain: it must be a FLOAT attribute on the POINT")
    assert bpy.ops.atoll.add_fitness_mask() == {"FINISHED"}, "the button replaces a mask of the wrong kind"
    _object_mode()
    attribute = mesh.attributes[ecosystem_build.MASK_ATTRIBUTE]
    assert (attribute.domain, attribute.data_type) == ("POINT", "FLOAT")
    values = np.ones(len(mesh.vertices), dtype=np.float32)
    values[5] = 2.0
    attribute.data.foreach_set("value", values)
    _refused(island, r"has values from 1 to 2: keep it within 0 \(nothing spawns\) and 1")
    values[5] = np.nan
    attribute.data.foreach_set("value", values)
    _refused(island, r"'eco_mask' of 'Atoll Island' has non-finite values")
    _activate(island)
    plan = ecosystem_inputs.plan_ecosystem(
        bpy.context, island, dict(props.ecosystem_values(bpy.context.scene.atoll_ecosystem), use_fitness_mask=False)
    )
    assert plan.mask is None


def test_a_mask_on_a_sampled_mesh_lies_on_the_grid_of_its_heights():
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=20, y_subdivisions=20, size=200.0)
    ground = _activate(bpy.context.active_object)
    ground.rotation_euler = (0.0, 0.0, 0.3)  # not an axis-aligned grid: sampled from above
    bpy.context.view_layer.update()
    assert bpy.ops.atoll.add_fitness_mask() == {"FINISHED"}
    _object_mode()
    xy = world_vertices(ground)[:, :2]
    ground.data.attributes[ecosystem_build.MASK_ATTRIBUTE].data.foreach_set("value", (xy[:, 1] > 0.0).astype(np.float32))
    values = props.ecosystem_values(bpy.context.scene.atoll_ecosystem)
    plan = ecosystem_inputs.plan_ecosystem(bpy.context, ground, dict(values, resolution=40))
    assert plan.grid.kind == "SAMPLED" and plan.mask.shape == plan.grid.shape and plan.mask.dtype == np.float32
    ny, nx = plan.grid.shape
    x, y = np.meshgrid(
        plan.grid.origin[0] + plan.grid.cell_size[0] * np.arange(nx), plan.grid.origin[1] + plan.grid.cell_size[1] * np.arange(ny)
    )
    u, v = np.cos(0.3) * x + np.sin(0.3) * y, -np.sin(0.3) * x + np.cos(0.3) * y  # in the grid mesh's own axes
    inside = (np.abs(u) < 95.0) & (np.abs(v) < 95.0)
    assert (plan.mask[inside & (y < -15.0)] < 1e-3).all() and (plan.mask[inside & (y > 15.0)] > 1.0 - 1e-3).all()
    assert (plan.mask[~inside & ((np.abs(u) > 105.0) | (np.abs(v) > 105.0))] == 1.0).all(), "off the mesh: as without a mask"
    assert ((plan.mask >= 0.0) & (plan.mask <= 1.0)).all()


# --------------------------------------------------------------------------------------
# 4. Events
# --------------------------------------------------------------------------------------


def _shallow_polyps(water_level=0.0):
    polyps = _objects().get("coral_polyp")
    if polyps is None:
        return 0
    depth = water_level - world_vertices(polyps)[:, 2]
    return int(((depth > 0.0) & (depth < 20.0)).sum())


def test_a_water_level_event_leaves_fewer_living_shallow_corals(island):
    assert bpy.ops.atoll.grow_ecosystem(**FRESH) == {"FINISHED"}
    control = _shallow_polyps()
    assert control >= 3
    assert "events" not in _section()
    _activate(island)
    assert bpy.ops.atoll.add_ecosystem_event(kind="WATER_LEVEL") == {"FINISHED"}
    event = bpy.context.scene.atoll_ecosystem.events[0]
    event.start, event.end, event.amount = 0.0, 1.0, -30.0
    _activate(island)
    assert bpy.ops.atoll.grow_ecosystem(**FRESH) == {"FINISHED"}
    assert _section()["events"] == [{"kind": "water_level", "start": 0.0, "end": 1.0, "amount": -30.0}]
    assert _shallow_polyps() < control, "the sea fell: corals live deeper"
    assert _shallow_polyps(-30.0) > 0, "they grow at their depth below the new level"
    assert "1 event" in bpy.context.scene.atoll_ecosystem.last_summary


def test_each_event_kind_writes_only_its_keys():
    events = [
        {"kind": kind, "start": 1.0, "end": 2.0, "amount": -1.0, "centre": [10.0, 20.0], "sigma": 50.0, "wind": [0.0, 3.0]}
        for kind in ecosystem_inputs.EVENT_FIELDS
    ]
    section = ecosystem_inputs.section_events(events)
    assert section == [
        {"kind": "water_level", "start": 1.0, "end": 2.0, "amount": -1.0},
        {"kind": "subsidence", "start": 1.0, "end": 2.0, "amount": -1.0, "centre": [10.0, 20.0], "sigma": 50.0},
        {"kind": "storm", "start": 1.0, "end": 2.0, "centre": [10.0, 20.0], "sigma": 50.0, "wind": [0.0, 3.0]},
        {"kind": "temperature", "start": 1.0, "end": 2.0, "amount": -1.0},
    ]


def test_an_event_that_ends_before_it_starts_is_refused(island):
    settings = bpy.context.scene.atoll_ecosystem
    assert bpy.ops.atoll.add_ecosystem_event(kind="WATER_LEVEL") == {"FINISHED"}
    assert bpy.ops.atoll.add_ecosystem_event(kind="STORM") == {"FINISHED"}
    storm = settings.events[1]
    assert tuple(storm.centre) == pytest.approx(tuple(world_vertices(island)[:, :2].mean(axis=0)), abs=100.0)
    storm.start, storm.end = 5.0, 2.0
    _refused(island, r"Event 2 \(Storm\): End 2 s comes before Start 5 s", continue_run=False)


def test_the_event_list_adds_removes_and_shows_each_kinds_fields(island):
    settings = bpy.context.scene.atoll_ecosystem
    assert not bpy.ops.atoll.remove_ecosystem_event.poll(), "nothing to remove"
    log = _draw(panel.ATOLL_PT_ecosystem_events)
    assert ("operator", "atoll.add_ecosystem_event") in log and ("template_list", "events") not in log
    for kind in ("WATER_LEVEL", "SUBSIDENCE", "STORM", "TEMPERATURE"):
        assert bpy.ops.atoll.add_ecosystem_event(kind=kind) == {"FINISHED"}
    assert [e.kind for e in settings.events] == ["WATER_LEVEL", "SUBSIDENCE", "STORM", "TEMPERATURE"]
    assert settings.active_event == 3
    shown = {}
    for index, event in enumerate(settings.events):
        settings.active_event = index
        log = _draw(panel.ATOLL_PT_ecosystem_events)
        assert ("template_list", "events") in log
        shown[event.kind] = {name for kind, name in log if kind == "prop"} - {"kind", "start", "end"}
    assert shown == {
        "WATER_LEVEL": {"amount"},
        "SUBSIDENCE": {"amount", "centre", "sigma"},
        "STORM": {"centre", "sigma", "wind"},
        "TEMPERATURE": {"amount"},
    }
    assert layout.event_summary(settings.events[0]) == "Water Level -2 m, 0 s"
    settings.active_event = 1
    assert bpy.ops.atoll.remove_ecosystem_event() == {"FINISHED"}
    assert [e.kind for e in settings.events] == ["WATER_LEVEL", "STORM", "TEMPERATURE"]


# --------------------------------------------------------------------------------------
# 5. The currents' arrows
# --------------------------------------------------------------------------------------


def test_the_currents_show_as_arrows_along_the_water(island):
    assert bpy.ops.atoll.grow_ecosystem(**FRESH) == {"FINISHED"}
    arrows = bpy.data.objects[ecosystem_build.CURRENTS_OBJECT]
    assert arrows.users_collection[0].name == ecosystem_build.COLLECTION_NAME
    mesh = arrows.data
    assert 4 <= len(mesh.vertices) <= 4 * ecosystem_build.ARROWS_PER_SIDE**2 and len(mesh.vertices) % 4 == 0
    assert len(mesh.edges) == 3 * len(mesh.vertices) // 4 and len(mesh.polygons) == 0
    co = world_vertices(arrows).reshape(-1, 4, 3)
    direction = co[:, 1, :2] - co[:, 0, :2]
    centres = 0.5 * (co[:, 0, :2] + co[:, 1, :2])
    terrain = world_vertices(island)[:, :2]
    nearest = np.argmin(np.linalg.norm(terrain[None, :, :] - centres[:, None, :], axis=2), axis=1)
    flow = _currents(island.data)[nearest]
    cosine = (direction * flow).sum(axis=1) / (np.linalg.norm(direction, axis=1) * np.linalg.norm(flow, axis=1))
    assert (cosine > 0.999).all(), "each arrow points downstream"
    length = np.linalg.norm(direction, axis=1)
    speed = np.linalg.norm(flow, axis=1)
    assert np.corrcoef(length, speed)[0, 1] > 0.99, "longer where the water is faster"
    assert (co[:, :, 2] >= -1e-3).all(), "at the water surface or above"
    # replaced by the next run, and gone when they are not asked for
    _activate(island)
    assert bpy.ops.atoll.grow_ecosystem(**FRESH) == {"FINISHED"}
    assert [o.name for o in bpy.data.objects if o.name.startswith(ecosystem_build.CURRENTS_OBJECT)] == [
        ecosystem_build.CURRENTS_OBJECT
    ]
    _activate(island)
    assert bpy.ops.atoll.grow_ecosystem(show_currents=False, **FRESH) == {"FINISHED"}
    assert bpy.data.objects.get(ecosystem_build.CURRENTS_OBJECT) is None
    assert all(m.users > 0 for m in bpy.data.meshes)


# --------------------------------------------------------------------------------------
# 6. Show Materials
# --------------------------------------------------------------------------------------


def test_show_materials_puts_the_materials_on_the_terrain_and_gives_its_own_back(island, atoll, tmp_path):
    own = island.active_material
    assert own is not None
    assert bpy.ops.atoll.grow_ecosystem(**FRESH) == {"FINISHED"}
    settings = bpy.context.scene.atoll_ecosystem
    settings.show_materials = True
    material = bpy.data.materials[ecosystem_build.MATERIALS_MATERIAL]
    assert island.active_material == material
    assert island.material_slots[0].link == "OBJECT"
    assert list(island.data.materials) == [own], "the mesh keeps its own material"
    attributes = {n.attribute_name for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeAttribute"}
    assert attributes == {f"eco_{name}" for name in atoll.default_definitions()["materials"]}
    assert all(n.attribute_type == "GEOMETRY" for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeAttribute")
    output = next(n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    bsdf = output.inputs["Surface"].links[0].from_node
    assert bsdf.bl_idname == "ShaderNodeBsdfPrincipled" and bsdf.inputs["Base Color"].is_linked
    colours = {n.label: tuple(n.inputs[7].default_value)[:3] for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeMix"}
    sand, polyps, rock = colours["sand"], colours["polyps"], colours["rock_deposit"]
    assert sand[0] > sand[1] > sand[2] > 0.3, "sand is beige"
    assert polyps[0] > 0.8 and polyps[1] < 0.5, "coral pink"
    assert max(rock) - min(rock) < 0.05, "rock grey"
    # a new run keeps showing them, with the new amounts, on the same material
    _activate(island)
    assert bpy.ops.atoll.grow_ecosystem(**FRESH) == {"FINISHED"}
    assert island.active_material.name == ecosystem_build.MATERIALS_MATERIAL
    assert len([m for m in bpy.data.materials if m.name.startswith(ecosystem_build.MATERIALS_MATERIAL)]) == 1
    on = _render_top_view(tmp_path / "on.png", island)
    settings.show_materials = False
    assert island.active_material == own and island.material_slots[0].link == "DATA"
    assert list(island.data.materials) == [own]
    assert np.abs(on - _render_top_view(tmp_path / "off.png", island)).mean() > 0.05, "Cycles renders the materials"


def _render_top_view(path, terrain, size=16):
    """A tiny Cycles picture of *terrain* alone seen from above, (size, size, 3)."""
    scene = bpy.context.scene
    for obj in scene.objects:
        obj.hide_render = obj.type == "MESH" and obj != terrain or obj.type in ("CURVE", "GREASEPENCIL")
    if scene.camera is None:
        camera = bpy.data.objects.new("Top", bpy.data.cameras.new("Top"))
        scene.collection.objects.link(camera)
        camera.data.type, camera.data.ortho_scale, camera.data.clip_end = "ORTHO", 5000.0, 10000.0
        camera.location = (0.0, 0.0, 3000.0)
        scene.camera = camera
        sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
        scene.collection.objects.link(sun)
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 1
    scene.cycles.use_denoising = False
    scene.render.resolution_x = scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(str(path))
    pixels = np.array(image.pixels[:], dtype=np.float32).reshape(size, size, -1)[..., :3]
    bpy.data.images.remove(image)
    return pixels


def test_show_materials_on_a_mesh_without_material_adds_and_removes_a_slot():
    bpy.ops.mesh.primitive_cone_add(vertices=32, radius1=60.0, depth=14.0, location=(0.0, 0.0, -7.0))
    cone = _activate(bpy.context.active_object)
    assert len(cone.material_slots) == 0
    bpy.context.scene.atoll_ecosystem.show_materials = True  # before any run: nothing to show
    assert len(cone.material_slots) == 0
    assert bpy.ops.atoll.grow_ecosystem(resolution=48, **FRESH) == {"FINISHED"}
    assert cone.active_material.name == ecosystem_build.MATERIALS_MATERIAL
    bpy.context.scene.atoll_ecosystem.show_materials = False
    assert len(cone.material_slots) == 0 and len(cone.data.materials) == 0


# --------------------------------------------------------------------------------------
# 7. The worker process
# --------------------------------------------------------------------------------------


def test_the_worker_preference_runs_the_ecosystem_in_the_worker_job(island, monkeypatch, atoll):
    """With the preference on, Grow Ecosystem hands the engine's worker job (atoll.jobs.EcosystemJob,
    here a stand-in that runs in this process) the plan's plain inputs, and writes what it gives back."""
    monkeypatch.setattr(ops, "use_worker_process", lambda context=None: True)
    made = []

    class Inputs(types.SimpleNamespace):
        def __init__(self, scene, height, origin, cell_size, mask=None):
            super().__init__(scene=scene, height=height, origin=origin, cell_size=cell_size, mask=mask)

    class WorkerJob(atoll.jobs.EngineJob):
        kind = "ecosystem"

        def __init__(self, spec, worker=False):
            super().__init__(spec, worker=False)  # the stand-in runs here, as the child would
            made.append((spec, worker))

        @staticmethod
        def compute(spec, token):
            return atoll.run_ecosystem(spec.scene, spec.height, spec.origin, spec.cell_size, job=token), {}

    monkeypatch.setattr(atoll.jobs, "EcosystemJob", WorkerJob)
    monkeypatch.setattr(atoll.ecosystem, "EcosystemInputs", Inputs)
    assert bpy.ops.atoll.grow_ecosystem(**FRESH) == {"FINISHED"}
    ((spec, worker),) = made
    assert worker is True and spec.mask is None and spec.scene["ecosystem"]["iterations"] == 3
    assert spec.height.shape == (32, 32) and _objects()


def _run_state(island):
    out = {o.name: world_vertices(o).round(4).tolist() for o in _objects().values() if o.type == "MESH"}
    out.update({o.name: [s.tolist() for s in _splines(o)] for o in _objects().values() if o.type == "CURVE"})
    out["time"] = bpy.data.collections[ecosystem_build.COLLECTION_NAME][ecosystem_build.TIME_PROPERTY]
    out["sand"] = mesh_attribute(island.data, "eco_sand", np.float32).tolist()
    return out


def test_the_worker_process_grows_what_blender_grows(island, monkeypatch, atoll):
    assert bpy.ops.atoll.add_fitness_mask() == {"FINISHED"}
    _object_mode()
    east = (world_vertices(island)[:, 0] > 0.0).astype(np.float32)
    island.data.attributes[ecosystem_build.MASK_ATTRIBUTE].data.foreach_set("value", east)
    _activate(island)
    assert bpy.ops.atoll.grow_ecosystem(**FRESH) == {"FINISHED"}
    here = _run_state(island)
    monkeypatch.setattr(ops, "use_worker_process", lambda context=None: True)
    values = dict(props.ecosystem_values(bpy.context.scene.atoll_ecosystem), **FRESH)
    job = ops.ecosystem_job(ecosystem_inputs.plan_ecosystem(bpy.context, island, values), worker=True)
    assert job.worker
    _activate(island)
    assert bpy.ops.atoll.grow_ecosystem(**FRESH) == {"FINISHED"}
    assert _run_state(island) == here


def _draw(panel_class):
    log = []

    class Recorder(LayoutRecorder):
        def _child(self, *args, **kwargs):
            return Recorder(self.log)

        box = column = row = _child

        def template_list(self, list_type, list_id, owner, name, active_owner, active_name, rows=5):
            assert hasattr(bpy.types, list_type), list_type
            assert name in owner.bl_rna.properties and active_name in active_owner.bl_rna.properties
            self.log.append(("template_list", name))

    fake = type("FakePanel", (), {"layout": Recorder(log)})()
    panel_class.draw(fake, bpy.context)
    return log


def test_the_panel_offers_the_currents_layer_the_mask_and_show_materials(island, sketch_object):
    log = _draw(panel.ATOLL_PT_ecosystem)
    drawn = {name for kind, name in log if kind == "prop"}
    assert {
        "continue_run",
        "use_current_strokes",
        "current_speed",
        "current_sigma",
        "use_fitness_mask",
        "show_currents",
        "show_materials",
    } <= drawn
    assert ("operator", "atoll.add_currents_layer") in log
    assert ("operator", "atoll.add_fitness_mask") in log
    assert bpy.ops.atoll.add_currents_layer() == {"FINISHED"}
    _activate(island)
    assert bpy.ops.atoll.add_fitness_mask() == {"FINISHED"}
    _object_mode()
    log = _draw(panel.ATOLL_PT_ecosystem)
    assert ("operator", "atoll.add_currents_layer") not in log and ("operator", "atoll.add_fitness_mask") not in log
    assert any(kind == "label" and "eco_mask" in text for kind, text in log)
    assert panel.ATOLL_PT_ecosystem_events.bl_parent_id == panel.ATOLL_PT_ecosystem.bl_idname


def test_the_stroke_defaults_are_the_sections():
    """The panel's Speed and Width σ start at the section's own defaults (docs/scene-file.md)."""
    operator = bpy.ops.atoll.grow_ecosystem.get_rna_type().properties
    assert math.isclose(operator["current_speed"].default, 1.0) and math.isclose(operator["current_sigma"].default, 10.0)
    assert operator["continue_run"].default is True
