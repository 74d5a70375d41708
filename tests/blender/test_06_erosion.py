"""Erode: the operator against the API, volumes, flow strokes, the job (cancel, modal), bad input."""

import json
import time
import types

import bpy
import numpy as np
import pytest
from gp_tools import FakeWindowManager, LayoutRecorder, event, mesh_attribute, world_vertices
from gp_tools import activate as _activate

from addon import erosion_build, scene_build, sketch
from addon.ui import ops, panel, props

RES = 64
RAIN = {"preset": "rain", "particles": 200, "iterations": 2}
# A tiny voxel run: 24 x 24 island samples, 10 voxel layers.
COASTAL = {"preset": "coastal", "particles": 50, "iterations": 1, "overrides": json.dumps({"terrain": {"cells": [24, 24, 10]}})}


@pytest.fixture
def island(sketch_object):
    """An Atoll island (RES²), active and selected."""
    assert bpy.ops.atoll.island_from_sketch(resolution=RES) == {"FINISHED"}
    return _activate(bpy.data.objects[scene_build.ISLAND_NAME])


@pytest.fixture
def small_island(sketch_object):
    assert bpy.ops.atoll.island_from_sketch(resolution=24) == {"FINISHED"}
    return _activate(bpy.data.objects[scene_build.ISLAND_NAME])


def _snapshot():
    """What a failed or cancelled erosion must leave exactly as it was."""
    data = bpy.data
    state = {
        kind: sorted(block.name for block in getattr(data, kind))
        for kind in ("objects", "meshes", "volumes", "curves", "materials")
    }
    state["positions"] = {o.name: world_vertices(o).round(4).tobytes() for o in data.objects if o.type == "MESH"}
    state["attributes"] = {m.name: sorted(a.name for a in m.attributes) for m in data.meshes}
    state["balance"] = bpy.context.scene.atoll_erosion.last_balance
    return state


def _counts():
    return {kind: len(getattr(bpy.data, kind)) for kind in ("objects", "meshes", "volumes", "curves")}


def _api_inputs(island_obj, atoll):
    """The island's grid exactly as the engine made it."""
    result = atoll.generate_island(scene_build.stored_scene(island_obj))
    return result


def test_operator_and_api_give_the_same_arrays(island, atoll):
    regions = mesh_attribute(island.data, "region", np.int32)
    before = world_vertices(island)[:, 2].copy()
    assert bpy.ops.atoll.erode(**RAIN) == {"FINISHED"}

    # The operator ran exactly this spec (the preset scaled to the island's extent) ...
    water_level = scene_build.stored_scene(island)["island"]["water_level"]
    grid = _api_inputs(island, atoll)
    ny, nx = grid.height.shape
    low = (grid.origin[0], grid.origin[1], float(grid.height.min()))
    high = (low[0] + (nx - 1) * grid.cell_size[0], low[1] + (ny - 1) * grid.cell_size[1], float(grid.height.max()))
    scaled = atoll.erosion_scale.scale_preset(atoll.erosion_preset("rain"), low, high, grid_terrain=True)
    scene = json.loads(island[erosion_build.EROSION_PROPERTY])
    particle = scene["erosion"].pop("particle")
    assert scene == {"erosion": {"preset": "rain", "particles": 200, "iterations": 2, "seed": 0, "water_level": water_level}}
    assert particle["radius"] == pytest.approx(20.0 * scaled.scale)
    scene["erosion"]["particle"] = particle
    # ... on the island's own grid: through the API it gives what the mesh now holds.
    result = atoll.erode(scene, height=grid.height, origin=grid.origin, cell_size=grid.cell_size)
    assert result.representation == "height_field"
    mesh = island.data
    assert len(mesh.vertices) == RES * RES
    np.testing.assert_array_equal(mesh_attribute(mesh, "erosion", np.float32), result.erosion.ravel())
    np.testing.assert_array_equal(mesh_attribute(mesh, "deposition", np.float32), result.deposition.ravel())
    np.testing.assert_array_equal(mesh_attribute(mesh, "height", np.float32), result.height.ravel())
    np.testing.assert_allclose(world_vertices(island)[:, 2], result.height.ravel(), rtol=0, atol=1e-4)
    assert not np.allclose(world_vertices(island)[:, 2], before), "the heights changed"
    assert result.erosion.max() > 0.0 and result.deposition.max() > 0.0
    np.testing.assert_array_equal(mesh_attribute(mesh, "region", np.int32), regions)
    kinds = {a.name: (a.data_type, a.domain) for a in mesh.attributes}
    assert kinds["erosion"] == kinds["deposition"] == ("FLOAT", "POINT")
    assert island.active_material is not None and island.active_material.name == scene_build.ISLAND_MATERIAL_NAME
    assert mesh.validate(verbose=False) is False
    # the mass balance reaches the sidebar and the object
    report = json.loads(island[erosion_build.REPORT_PROPERTY])
    assert report["detached"] == pytest.approx(result.report["detached"])
    assert bpy.context.scene.atoll_erosion.last_balance == atoll.erosion_spec.balance_text(result.report)
    assert bpy.context.scene.atoll_erosion.last_balance.startswith("Eroded ")


def test_volumes_go_next_to_the_saved_blend_with_relative_paths(small_island, tmp_path):
    """Eroded while the file is unsaved, the VDB waits in the temporary folder; saving the .blend
    copies it next to the file and makes the Volume's path relative; reopened, the volume reads it.
    Eroded in a saved file, it goes there at once, relative."""
    assert not bpy.data.filepath
    assert bpy.ops.atoll.erode(result_mode="NEW", **COASTAL) == {"FINISHED"}
    volume = bpy.data.objects[f"{small_island.name} Volume"].data
    waiting = bpy.path.abspath(volume.filepath)
    assert waiting.startswith(erosion_build.unsaved_folder())
    blend = tmp_path / "reef" / "island.blend"
    blend.parent.mkdir()
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    assert volume.filepath.startswith("//atoll_export/erosion/"), volume.filepath
    moved = tmp_path / "reef" / volume.filepath[2:]
    assert moved.is_file() and moved.read_bytes() == open(waiting, "rb").read()

    bpy.ops.wm.open_mainfile(filepath=str(blend))
    volume = bpy.data.objects[f"{scene_build.ISLAND_NAME} Volume"].data
    assert volume.filepath.startswith("//atoll_export/erosion/")
    assert volume.grids.load(), volume.grids.error_message
    assert "density" in {g.name for g in volume.grids}

    _activate(bpy.data.objects[scene_build.ISLAND_NAME])
    assert bpy.ops.atoll.erode(result_mode="NEW", **COASTAL) == {"FINISHED"}
    again = bpy.data.objects[f"{scene_build.ISLAND_NAME} Volume"].data
    assert again.filepath.startswith("//atoll_export/erosion/"), again.filepath
    assert (tmp_path / "reef" / again.filepath[2:]).is_file()


def test_voxel_preset_makes_a_volume_and_a_mesh(small_island):
    counts = _counts()
    assert bpy.ops.atoll.erode(result_mode="NEW", **COASTAL) == {"FINISHED"}
    volume_obj = bpy.data.objects[f"{small_island.name} Volume"]
    assert volume_obj.type == "VOLUME"
    volume = volume_obj.data
    assert volume.grids.load(), volume.grids.error_message
    assert {"density", "erosion", "deposition"} <= {g.name for g in volume.grids}
    material = volume_obj.active_material
    assert material is not None and material.name == erosion_build.VOLUME_MATERIAL_NAME
    nodes = {n.bl_idname for n in material.node_tree.nodes}
    assert "ShaderNodeVolumePrincipled" in nodes
    eroded = bpy.data.objects[f"{small_island.name} Eroded"]
    assert eroded.type == "MESH" and len(eroded.data.polygons) > 0
    assert {"erosion", "deposition", "region"} <= {a.name for a in eroded.data.attributes}
    assert _counts()["objects"] == counts["objects"] + 2
    assert len(small_island.data.vertices) == 24 * 24, "New Object leaves the input alone"
    assert bpy.context.active_object == eroded


def test_rerunning_does_not_pile_up(small_island):
    assert bpy.ops.atoll.erode(particles=20, iterations=1) == {"FINISHED"}
    first = _counts()
    assert bpy.ops.atoll.erode(particles=20, iterations=1) == {"FINISHED"}
    assert _counts() == first
    assert bpy.ops.atoll.erode(**COASTAL) == {"FINISHED"}
    with_volume = _counts()
    assert with_volume["volumes"] == 1
    assert bpy.ops.atoll.erode(**COASTAL) == {"FINISHED"}
    assert _counts() == with_volume
    _activate(small_island)
    assert bpy.ops.atoll.erode(particles=20, iterations=1, result_mode="NEW") == {"FINISHED"}
    with_copy = _counts()
    _activate(small_island)
    assert bpy.ops.atoll.erode(particles=20, iterations=1, result_mode="NEW") == {"FINISHED"}
    assert _counts() == with_copy
    assert len([o for o in bpy.data.objects if o.name.startswith(f"{small_island.name} Eroded")]) == 1


def test_the_job_can_be_cancelled(small_island, atoll):
    before = _snapshot()
    values = props.erosion_values(bpy.context.scene.atoll_erosion)
    values.update(particles=100000, iterations=100)
    plan = erosion_build.plan_erosion(bpy.context, small_island, values)
    job = atoll.jobs.ErosionJob(plan.inputs).start()
    done, progress = job.poll()
    assert not done and 0.0 <= progress < 1.0
    assert atoll.jobs.running_jobs() == [job]
    assert not bpy.ops.atoll.erode.poll(), "one erosion at a time"
    assert job.cancel(timeout=30.0)
    assert job.poll()[0] and job.cancelled
    with pytest.raises(atoll.Cancelled):
        job.result()
    assert atoll.jobs.running_jobs() == []

    fake = _FakeOperator()
    assert ops.ATOLL_OT_erode.finish(fake, bpy.context, plan, job) == {"CANCELLED"}
    assert fake.reports == [({"INFO"}, "Erosion cancelled")]
    assert _snapshot() == before


class _FakeOperator(types.SimpleNamespace):
    """Stands in for the operator instance (bpy.ops raises on ERROR reports and runs no modal)."""

    def __init__(self, **values):
        super().__init__(reports=[], _timer=None, **values)

    def report(self, kind, message):
        self.reports.append((kind, message))

    def _end_modal(self, context):
        ops.ATOLL_OT_erode._end_modal(self, context)

    def finish(self, context, plan, job):
        return ops.ATOLL_OT_erode.finish(self, context, plan, job)


def _modal_operator(island_obj, atoll, **changes):
    values = props.erosion_values(bpy.context.scene.atoll_erosion)
    values.update(changes)
    plan = erosion_build.plan_erosion(bpy.context, island_obj, values)
    return _FakeOperator(_job=atoll.jobs.ErosionJob(plan.inputs).start(), _erosion_plan=plan)


def test_modal_escape_cancels_and_leaves_the_scene(small_island, atoll):
    before = _snapshot()
    fake = _modal_operator(small_island, atoll, particles=100000, iterations=100)
    assert ops.ATOLL_OT_erode.modal(fake, bpy.context, event("MOUSEMOVE")) == {"PASS_THROUGH"}
    assert ops.ATOLL_OT_erode.modal(fake, bpy.context, event("TIMER")) == {"RUNNING_MODAL"}
    time.sleep(0.3)  # well under way (the whole run takes minutes)
    assert not fake._job.done
    start = time.monotonic()
    assert ops.ATOLL_OT_erode.modal(fake, bpy.context, event("ESC", "PRESS")) == {"CANCELLED"}
    elapsed = time.monotonic() - start
    assert elapsed < 0.2, f"Esc blocked the UI for {elapsed:.3f} s"
    assert fake.reports == [({"INFO"}, "Erosion cancelled")]
    assert fake._job.wait(60.0) and fake._job.cancelled, "the run stops on its own after Esc"
    assert _snapshot() == before


def test_the_worker_preference_erodes_in_a_worker_process(small_island, monkeypatch, atoll):
    assert bpy.ops.atoll.erode(particles=40, iterations=1, result_mode="NEW") == {"FINISHED"}
    eroded = bpy.data.objects[f"{small_island.name} Eroded"]
    here = {name: mesh_attribute(eroded.data, name, np.float32) for name in ("erosion", "deposition", "height")}
    made, real = [], atoll.jobs.ErosionJob
    monkeypatch.setattr(ops, "use_worker_process", lambda context=None: True)
    monkeypatch.setattr(atoll.jobs, "ErosionJob", lambda inputs, worker=False: made.append(worker) or real(inputs, worker=worker))
    _activate(small_island)
    assert bpy.ops.atoll.erode(particles=40, iterations=1, result_mode="NEW") == {"FINISHED"}
    assert made == [True]
    for name, values in here.items():
        np.testing.assert_array_equal(mesh_attribute(eroded.data, name, np.float32), values)


def test_modal_timer_writes_the_result_when_done(small_island, atoll):
    fake = _modal_operator(small_island, atoll, particles=30, iterations=1)
    assert fake._job.wait(60.0)
    assert "erosion" not in small_island.data.attributes, "nothing is written before the job is seen done"
    assert ops.ATOLL_OT_erode.modal(fake, bpy.context, event("TIMER")) == {"FINISHED"}
    assert "erosion" in small_island.data.attributes
    assert fake.reports[-1][0] == {"INFO"} and fake.reports[-1][1].startswith("Eroded ")


def _plane(name, n=4, faces=True):
    mesh = bpy.data.meshes.new(name)
    xs, ys = np.meshgrid(np.linspace(-10, 10, n), np.linspace(-10, 10, n))
    co = np.column_stack([xs.ravel(), ys.ravel(), 0.2 * xs.ravel()]).astype(np.float32)
    mesh.vertices.add(len(co))
    mesh.vertices.foreach_set("co", co.ravel())
    if faces:
        k = np.arange(n * n).reshape(n, n)
        quads = np.stack([k[:-1, :-1], k[:-1, 1:], k[1:, 1:], k[1:, :-1]], axis=-1).reshape(-1)
        mesh.loops.add(len(quads))
        mesh.loops.foreach_set("vertex_index", quads.astype(np.int32))
        mesh.polygons.add(len(quads) // 4)
        mesh.polygons.foreach_set("loop_start", np.arange(0, len(quads), 4, dtype=np.int32))
    mesh.update(calc_edges=True)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return _activate(obj)


def _no_faces():
    _plane("Points", faces=False)


def _empty_mesh():
    obj = bpy.data.objects.new("Empty Mesh", bpy.data.meshes.new("Empty Mesh"))
    bpy.context.scene.collection.objects.link(obj)
    _activate(obj)


def _nan_vertex():
    obj = _plane("Broken")
    co = np.zeros(len(obj.data.vertices) * 3, dtype=np.float32)
    obj.data.vertices.foreach_get("co", co)
    co[5] = np.nan
    obj.data.vertices.foreach_set("co", co)


BAD = [
    (_no_faces, {}, r"no faces"),
    (_empty_mesh, {}, r"empty"),
    (_nan_vertex, {}, r"non-finite.*vertex"),
    (None, {"particles": 0}, r"Particles per iteration is 0"),
    (None, {"iterations": 0}, r"Iterations is 0"),
    (None, {"particles": 1_000_000, "iterations": 11}, r"at most 10,000,000"),
    (None, {"overrides": "{not json"}, r"not valid JSON"),
    (None, {"overrides": json.dumps({"particle": {"restitution": 5}})}, r"erosion\.particle\.restitution"),
    (None, {"flow_source": "VDB", "vdb_path": "/nonexistent/flow.vdb"}, r"does not exist"),
    (None, {"resolution": 1}, r"Resolution 1"),
]


def test_the_counts_are_checked_against_the_engines_limits(atoll):
    limits = atoll.LIMITS
    check = atoll.erosion_spec.check_counts
    check(limits["particles_per_iteration"], limits["particles"] // limits["particles_per_iteration"])
    with pytest.raises(ValueError, match=f"at most {limits['particles_per_iteration']:,}$"):
        check(limits["particles_per_iteration"] + 1, 1)
    with pytest.raises(ValueError, match=f"at most {limits['iterations']:,}$"):
        check(1, limits["iterations"] + 1)
    with pytest.raises(ValueError, match=f"at most {limits['particles']:,} in one run"):
        check(limits["particles_per_iteration"], limits["particles"] // limits["particles_per_iteration"] + 1)
    # the sliders stop at the same limits
    operator_props = bpy.ops.atoll.erode.get_rna_type().properties
    assert operator_props["particles"].hard_max == limits["particles_per_iteration"]
    assert operator_props["iterations"].hard_max == limits["iterations"]


@pytest.mark.parametrize(
    "damage, changes, message", BAD, ids=[(d.__name__.strip("_") if d else next(iter(c))) for d, c, _ in BAD]
)
def test_bad_input_is_reported_and_changes_nothing(small_island, damage, changes, message):
    if damage is not None:
        damage()
    bpy.context.view_layer.update()
    before = _snapshot()
    kwargs = {"particles": 20, "iterations": 1, **changes}
    with pytest.raises(RuntimeError, match=r"(?i)error: .*(" + message + ")"):
        bpy.ops.atoll.erode(**kwargs)
    assert _snapshot() == before


def test_an_engine_error_leaves_the_scene(small_island, monkeypatch, atoll):
    def explode(*args, **kwargs):
        raise atoll.SceneError("erosion.emitter.kind: 'sprinkler' is not an emitter")

    monkeypatch.setattr(atoll, "erode", explode)
    before = _snapshot()
    with pytest.raises(RuntimeError, match="Erosion: erosion.emitter.kind"):
        bpy.ops.atoll.erode(particles=20, iterations=1)
    assert _snapshot() == before


def test_a_failure_while_writing_removes_what_it_made(small_island, monkeypatch):
    def explode(*args, **kwargs):
        raise RuntimeError("volume trouble")

    monkeypatch.setattr(erosion_build, "_volume_material", explode)
    before = _snapshot()
    with pytest.raises(RuntimeError, match="volume trouble"):
        bpy.ops.atoll.erode(**COASTAL)
    assert _snapshot() == before


def test_any_mesh_is_sampled_from_above(atoll):
    plane = _plane("Slope", n=5)
    plane.rotation_euler = (0.0, 0.0, 0.3)  # not an axis-aligned grid any more
    bpy.context.view_layer.update()
    world = world_vertices(plane)
    grid = erosion_build.read_terrain(bpy.context, plane, resolution=16)
    assert grid.kind == "SAMPLED" and max(grid.shape) == 16
    ny, nx = grid.shape
    xs = grid.origin[0] + grid.cell_size[0] * np.arange(nx)
    np.testing.assert_allclose(grid.cell_size[0], grid.cell_size[1])
    assert grid.origin[0] == pytest.approx(world[:, 0].min()) and grid.origin[1] == pytest.approx(world[:, 1].min())
    # inside the rotated square the surface is the plane z = 0.2 x' (x' along the rotated axis)
    j, i = ny // 2, nx // 2
    x, y = xs[i], grid.origin[1] + grid.cell_size[1] * j
    xr = np.cos(0.3) * x + np.sin(0.3) * y
    assert grid.height[j, i] == pytest.approx(0.2 * xr, abs=1e-3)
    assert bpy.ops.atoll.erode(resolution=16, particles=20, iterations=1, particle_radius=1.0) == {"FINISHED"}
    assert len(plane.data.vertices) == nx * ny
    np.testing.assert_allclose(world_vertices(plane)[:, :2].min(axis=0), world[:, :2].min(axis=0), atol=1e-4)
    assert {"erosion", "deposition"} <= set(plane.data.attributes.keys())


def _evaluated_world(obj):
    """World positions of the vertices of *obj*'s evaluated mesh (modifiers applied)."""
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    co = np.zeros(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    evaluated.to_mesh_clear()
    m = np.array(obj.matrix_world)
    return co.reshape(-1, 3).astype(np.float64) @ m[:3, :3].T + m[:3, 3]


def _old_raycast_heights(context, obj, grid):
    """The add-on's former sampling, kept as the reference: one BVHTree ray straight down per sample
    of *grid*, in a Python loop, on the evaluated mesh in object space (NaN where nothing is hit)."""
    from mathutils import Matrix, Vector
    from mathutils.bvhtree import BVHTree

    depsgraph = context.evaluated_depsgraph_get()
    bvh = BVHTree.FromObject(obj, depsgraph)
    matrix = Matrix(np.array(obj.matrix_world).tolist())
    inverse = matrix.inverted()
    direction = (inverse.to_3x3() @ Vector((0.0, 0.0, -1.0))).normalized()
    z = _evaluated_world(obj)[:, 2]
    top = float(z.max()) + max(1.0, 0.01 * float(z.max() - z.min()))
    ny, nx = grid.shape
    heights = np.full((ny, nx), np.nan)
    for j in range(ny):
        for i in range(nx):
            start = inverse @ Vector((grid.origin[0] + grid.cell_size[0] * i, grid.origin[1] + grid.cell_size[1] * j, top))
            location = bvh.ray_cast(start, direction)[0]
            if location is not None:
                heights[j, i] = (matrix @ location).z
    return heights


def test_sampling_gives_the_heights_of_the_old_ray_cast_loop():
    """A rotated, scaled, displaced and subdivided mesh (a modifier: the evaluated mesh counts)."""
    plane = _plane("Hill", n=9)
    co = np.zeros(len(plane.data.vertices) * 3, dtype=np.float32)
    plane.data.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    co[:, 2] = 3.0 * np.sin(co[:, 0] / 3.0) * np.cos(co[:, 1] / 4.0)
    plane.data.vertices.foreach_set("co", co.ravel())
    plane.data.update()
    plane.modifiers.new("Smooth", "SUBSURF").levels = 1
    plane.rotation_euler = (0.2, -0.1, 0.7)
    plane.scale = (1.5, 0.8, 1.2)
    plane.location = (120.0, -40.0, 5.0)
    bpy.context.view_layer.update()
    grid = erosion_build.read_terrain(bpy.context, plane, resolution=40)
    assert grid.kind == "SAMPLED" and max(grid.shape) == 40
    old = _old_raycast_heights(bpy.context, plane, grid)
    hit = ~np.isnan(old)
    assert 0.3 * old.size < hit.sum() < old.size, "some samples lie outside the rotated outline"
    np.testing.assert_allclose(grid.height[hit], old[hit], rtol=0, atol=1e-4)
    # where the old loop met nothing, the lowest height of the evaluated mesh, as before
    np.testing.assert_allclose(grid.height[~hit], _evaluated_world(plane)[:, 2].min(), rtol=0, atol=1e-5)


def test_a_regular_grid_is_read_as_it_is(island, atoll):
    grid = erosion_build.read_terrain(bpy.context, island, resolution=0)
    engine_grid = _api_inputs(island, atoll)
    assert grid.kind == "GRID"
    assert grid.origin == engine_grid.origin and grid.cell_size == engine_grid.cell_size
    np.testing.assert_array_equal(grid.height, engine_grid.height)
    resampled = erosion_build.read_terrain(bpy.context, island, resolution=32)
    assert resampled.kind == "SAMPLED" and max(resampled.shape) == 32


def test_water_level_comes_from_the_island(sketch_object):
    assert bpy.ops.atoll.island_from_sketch(resolution=24, water_level=1.5) == {"FINISHED"}
    island_obj = _activate(bpy.data.objects[scene_build.ISLAND_NAME])
    assert bpy.ops.atoll.erode(particles=10, iterations=1) == {"FINISHED"}
    assert json.loads(island_obj[erosion_build.EROSION_PROPERTY])["erosion"]["water_level"] == 1.5
    assert bpy.ops.atoll.erode(particles=10, iterations=1, use_island_water_level=False, water_level=-3.0) == {"FINISHED"}
    assert json.loads(island_obj[erosion_build.EROSION_PROPERTY])["erosion"]["water_level"] == -3.0
    plane = _plane("Plain")  # 20 m wide, from z = -2 to 2 m
    assert bpy.ops.atoll.erode(particles=10, iterations=1, particle_radius=1.0, scale_to_terrain=False) == {"FINISHED"}
    assert json.loads(plane[erosion_build.EROSION_PROPERTY])["erosion"]["water_level"] == 0.0
    # scaled to the terrain, a mesh without a water level of its own takes the preset's, mapped:
    # rain's is at the bottom of its mountains, so at the bottom of the plane
    other = _plane("Other Plain")
    assert bpy.ops.atoll.erode(particles=10, iterations=1) == {"FINISHED"}
    assert json.loads(other[erosion_build.EROSION_PROPERTY])["erosion"]["water_level"] == pytest.approx(-2.0)


def test_flow_from_the_sketch_layers(small_island, sketch_object, atoll):
    assert bpy.ops.atoll.add_currents_layer() == {"FINISHED"}
    assert not bpy.ops.atoll.add_currents_layer.poll()
    layer = sketch_object.data.layers[atoll.sketch.CURRENTS_LAYER]
    current = np.array([[-300.0, -50.0, -5.0], [0.0, 0.0, -8.0], [300.0, 60.0, -5.0]])
    sketch.write_layer_strokes(layer.frames[0].drawing, [(current, False)], 1.0, 0)
    _activate(small_island)
    assert bpy.ops.atoll.erode(
        particles=20, iterations=1, flow_source="SKETCH", flow_width=80.0, flow_speed=2.0, flow_vertical_width=20.0
    ) == {"FINISHED"}
    flow = json.loads(small_island[erosion_build.EROSION_PROPERTY])["erosion"]["flow"]
    assert flow["water"]["kind"] == "strokes" and flow["water"]["vertical_width"] == 20.0
    (stroke,) = flow["water"]["strokes"]
    np.testing.assert_allclose(stroke["points"], current, atol=1e-4)
    assert stroke["width"] == 80.0 and stroke["speed"] == 2.0
    wind = sketch.read_flow_strokes(sketch_object, atoll.sketch.WIND_LAYER)
    assert len(flow["air"]["strokes"]) == len(wind) > 0
    np.testing.assert_allclose(flow["air"]["strokes"][0]["points"], wind[0], atol=1e-4)
    # the engine takes the same flow from the API
    assert atoll.resolve_erosion({"erosion": {"preset": "rain", "flow": flow}})["flow"]["water"]["kind"] == "strokes"


def test_flow_none_and_a_short_stroke(small_island, sketch_object, atoll):
    assert bpy.ops.atoll.erode(particles=10, iterations=1, flow_source="NONE") == {"FINISHED"}
    flow = json.loads(small_island[erosion_build.EROSION_PROPERTY])["erosion"]["flow"]
    assert flow == {"air": {"kind": "none"}, "water": {"kind": "none"}}
    drawing = sketch_object.data.layers[atoll.sketch.WIND_LAYER].frames[0].drawing
    drawing.resize_strokes(sizes=[1], indices=[0])
    before = _snapshot()
    with pytest.raises(RuntimeError, match="Layer 'wind': stroke 0 has 1 point"):
        bpy.ops.atoll.erode(particles=10, iterations=1, flow_source="SKETCH")
    assert _snapshot() == before


def test_trajectories_become_a_curve(small_island):
    assert bpy.ops.atoll.erode(particles=20, iterations=2, show_trajectories=True, trajectory_count=3) == {"FINISHED"}
    curve_obj = bpy.data.objects[f"{small_island.name} Trajectories"]
    assert curve_obj.type == "CURVE"
    splines = curve_obj.data.splines
    assert 0 < len(splines) <= 6 and all(s.type == "POLY" and len(s.points) >= 2 for s in splines)
    assert json.loads(small_island[erosion_build.EROSION_PROPERTY])["erosion"]["record_trajectories"] == 3


def test_presets_and_parameters(atoll):
    assert set(props.PRESET_NAMES) == set(atoll.EROSION_PRESETS), "the names the properties are defined with"
    assert atoll.erosion_spec.preset_values(atoll.erosion_preset(props.DEFAULT_EROSION_PRESET)) == props.PRESET_DEFAULTS
    items = {identifier: (name, description) for identifier, name, description, _, _ in props.preset_items(None, None)}
    assert set(items) == set(atoll.EROSION_PRESETS)
    for name in atoll.EROSION_PRESETS:  # the engine is loaded: the menu shows its titles and descriptions
        preset = atoll.erosion_preset(name)
        assert items[name][0] == preset["title"]
        assert preset["description"] in items[name][1]
    settings = bpy.context.scene.atoll_erosion
    assert settings.preset == "rain"
    settings.preset = "coastal"  # the sidebar loads the preset's values
    coastal = atoll.erosion_preset("coastal")["erosion"]
    assert settings.particles == coastal["particles"] and settings.iterations == coastal["iterations"]
    assert settings.particle_radius == pytest.approx(coastal["particle"]["radius"])
    assert settings.restitution == pytest.approx(coastal["particle"]["restitution"])
    # the operator and the sidebar share their definitions
    operator_props = bpy.ops.atoll.erode.get_rna_type().properties
    for name in props.EROSION_PARAMETER_NAMES:
        a, b = operator_props[name], props.AtollErosionSettings.bl_rna.properties[name]
        assert (a.type, a.subtype, a.name) == (b.type, b.subtype, b.name), name
    assert {"REGISTER", "UNDO"} <= ops.ATOLL_OT_erode.bl_options


def test_exec_takes_the_sidebar_values_and_preset_values(small_island, atoll):
    settings = bpy.context.scene.atoll_erosion
    settings.particles = 15
    settings.iterations = 1
    settings.seed = 7
    settings.particle_radius = 12.5
    assert bpy.ops.atoll.erode() == {"FINISHED"}
    stored = json.loads(small_island[erosion_build.EROSION_PROPERTY])["erosion"]
    assert (stored["particles"], stored["iterations"], stored["seed"]) == (15, 1, 7)
    assert stored["particle"] == {"radius": 12.5}, "only what differs from the preset"
    # naming another preset takes that preset's values for what the call leaves out
    assert bpy.ops.atoll.erode(preset="landslide", particles=10, iterations=1) == {"FINISHED"}
    stored = json.loads(small_island[erosion_build.EROSION_PROPERTY])["erosion"]
    assert stored["preset"] == "landslide" and set(stored["particle"]) == {"radius"}, "only the radius, scaled"
    side = max(small_island.dimensions[0], small_island.dimensions[1])
    assert stored["particle"]["radius"] == pytest.approx(50.0 * side / 2000.0, rel=1e-3)


def test_the_panel_draws_the_erosion(small_island):
    assert bpy.ops.atoll.erode(particles=10, iterations=1) == {"FINISHED"}
    log = []
    fake = type("FakePanel", (), {"layout": LayoutRecorder(log)})()
    panel.ATOLL_PT_erosion.draw(fake, bpy.context)
    assert ("operator", "atoll.erode") in log
    drawn = {name for kind, name in log if kind == "prop"}
    assert {
        "preset",
        "particles",
        "iterations",
        "particle_radius",
        "water_level",
        "flow_source",
        "result_mode",
        "resolution",
        "show_trajectories",
    } <= drawn
    assert any(kind == "label" and text.startswith("Eroded ") for kind, text in log)
    assert panel.ATOLL_PT_erosion.bl_parent_id == panel.ATOLL_PT_island.bl_idname
    bpy.context.scene.atoll_erosion.flow_source = "SKETCH"
    log.clear()
    panel.ATOLL_PT_erosion.draw(fake, bpy.context)
    assert {"flow_width", "flow_speed", "flow_vertical_width"} <= {name for kind, name in log if kind == "prop"}
    assert ("operator", "atoll.add_currents_layer") in log


def test_poll_needs_a_mesh(sketch_object):
    _activate(sketch_object)
    assert not bpy.ops.atoll.erode.poll()
    with pytest.raises(RuntimeError, match="Select a mesh"):
        bpy.ops.atoll.erode()


def test_balance_text(atoll):
    balance_text = atoll.erosion_spec.balance_text
    text = balance_text({"detached": 12.34, "deposited": 11.9, "suspended": 0.44, "lost": 0.0})
    assert text == "Eroded 12.3 m³, deposited 11.9 m³, 0.44 m³ still in suspension"
    assert "carried off" in balance_text({"detached": 1, "deposited": 0, "suspended": 0, "lost": 1})


def test_the_scene_says_only_what_changed(atoll):
    spec = atoll.erosion_spec
    preset = atoll.erosion_preset("rain")
    values = {**spec.preset_values(preset), "seed": 3}
    scene = spec.erosion_scene(values, preset, 0.0)
    assert scene == {
        "erosion": {
            "preset": "rain",
            "particles": preset["erosion"]["particles"],
            "iterations": preset["erosion"]["iterations"],
            "seed": 3,
            "water_level": 0.0,
        }
    }
    values["restitution"] = 0.3
    scene = spec.erosion_scene(values, preset, 0.0, overrides={"max_steps": 10, "particle": {"radius": 2.0}})
    assert scene["erosion"]["particle"] == {"restitution": 0.3, "radius": 2.0}
    assert scene["erosion"]["max_steps"] == 10
    assert atoll.resolve_erosion(scene)["erosion"]["particle"]["restitution"] == pytest.approx(0.3)


def test_the_job_runs_synchronously_like_in_a_thread(atoll):
    h = np.linspace(0.0, 30.0, 24 * 24, dtype=np.float32).reshape(24, 24)
    inputs = atoll.erosion_spec.ErosionInputs(
        scene={"erosion": {"preset": "rain", "particles": 30, "iterations": 1}},
        height=h,
        origin=(0.0, 0.0),
        cell_size=(10.0, 10.0),
    )
    here = atoll.jobs.ErosionJob(inputs).run()
    threaded = atoll.jobs.ErosionJob(inputs).start()
    start = time.perf_counter()
    while not threaded.poll()[0]:
        assert time.perf_counter() - start < 60.0
        time.sleep(0.01)
    there = threaded.result()
    np.testing.assert_array_equal(here.result.height, there.result.height)
    assert threaded.poll() == (True, 1.0)


class _FakeErode(_FakeOperator):
    """The operator's own invoke/modal/finish on a stand-in instance (the bpy module calls
    execute for INVOKE_DEFAULT: it has no events)."""

    _sync_from_scene = ops.ATOLL_OT_erode._sync_from_scene
    _plan = ops.ATOLL_OT_erode._plan
    _plan_or_report = ops.ATOLL_OT_erode._plan_or_report
    _new_job = ops.ATOLL_OT_erode._new_job
    _begin_modal = ops.ATOLL_OT_erode._begin_modal
    execute = ops.ATOLL_OT_erode.execute
    invoke = ops.ATOLL_OT_erode.invoke
    modal = ops.ATOLL_OT_erode.modal

    def __init__(self, **values):
        super().__init__(**props.erosion_values(bpy.context.scene.atoll_erosion), loaded_preset="")
        self.__dict__.update(values)
        self.properties = types.SimpleNamespace(is_property_set=lambda name: name in values)


def _window_context(island_obj):
    status = []
    context = types.SimpleNamespace(
        window=object(),
        window_manager=FakeWindowManager(),
        scene=bpy.context.scene,
        active_object=island_obj,
        view_layer=bpy.context.view_layer,
        selected_objects=[island_obj],
        evaluated_depsgraph_get=bpy.context.evaluated_depsgraph_get,
        workspace=types.SimpleNamespace(status_text_set=status.append),
    )
    return context, status


def test_invoke_runs_the_job_modally(small_island, monkeypatch):
    monkeypatch.setattr(ops, "has_event_loop", lambda context: True)
    context, status = _window_context(small_island)
    fake = _FakeErode(particles=100000, iterations=100)
    before = _snapshot()
    assert fake.invoke(context, event("NOTHING")) == {"RUNNING_MODAL"}
    wm = context.window_manager
    assert wm.handlers == [fake] and wm.timers[0].time_step == pytest.approx(0.1)
    assert status == ["Atoll: eroding… 0 % (Esc to cancel)"]
    assert fake.modal(context, event("TIMER")) == {"RUNNING_MODAL"}
    assert status[-1].startswith("Atoll: eroding… ") and status[-1].endswith(" % (Esc to cancel)")
    assert fake.modal(context, event("ESC", "PRESS")) == {"CANCELLED"}
    assert wm.removed == wm.timers and status[-1] is None
    assert fake.reports == [({"INFO"}, "Erosion cancelled")]
    assert _snapshot() == before

    # a short run: the timer sees it done and only then is the file written
    fake = _FakeErode(particles=30, iterations=1)
    assert fake.invoke(context, event("NOTHING")) == {"RUNNING_MODAL"}
    assert fake._job.wait(60.0)
    assert _snapshot() == before
    assert fake.modal(context, event("TIMER")) == {"FINISHED"}
    assert status[-1] is None and "erosion" in small_island.data.attributes


def test_invoke_reports_bad_input_before_starting(small_island, monkeypatch, atoll):
    monkeypatch.setattr(ops, "has_event_loop", lambda context: True)
    context, status = _window_context(small_island)
    fake = _FakeErode(particles=0)
    assert fake.invoke(context, event("NOTHING")) == {"CANCELLED"}
    assert fake.reports[0][0] == {"ERROR"} and "Particles per iteration is 0" in fake.reports[0][1]
    assert context.window_manager.handlers == [] and status == []
    assert atoll.jobs.running_jobs() == []


def _rock(name="Rock"):
    """A closed, UV-mapped rock: an icosphere of radius 6 m, 2562 vertices, standing at z = 8 m."""
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=4, radius=6.0, location=(3.0, -2.0, 8.0))
    rock = bpy.context.active_object
    rock.name = name
    rock.data.uv_layers.new(name="UVMap")
    return _activate(rock)


def test_mesh_surface_erodes_the_mesh_itself(atoll):
    rock = _rock()
    faces_before = len(rock.data.polygons)
    corners = np.zeros(len(rock.data.loops), dtype=np.int32)
    rock.data.loops.foreach_get("vertex_index", corners)
    before = world_vertices(rock)
    assert bpy.ops.atoll.erode(
        terrain="MESH",
        preset="rain",
        particles=150,
        iterations=2,
        particle_radius=1.5,
        use_island_water_level=False,
        water_level=-100.0,
    ) == {"FINISHED"}
    mesh = rock.data
    after = world_vertices(rock)
    # Same topology: polygons, corners and the UV map stay; vertices moved.
    assert len(mesh.polygons) == faces_before and len(mesh.vertices) == len(before)
    now = np.zeros(len(mesh.loops), dtype=np.int32)
    mesh.loops.foreach_get("vertex_index", now)
    assert np.array_equal(now, corners) and "UVMap" in mesh.uv_layers
    moved = np.linalg.norm(after - before, axis=1)
    assert moved.max() > 0.0
    erosion = mesh_attribute(mesh, "erosion", np.float32)
    deposition = mesh_attribute(mesh, "deposition", np.float32)
    assert erosion.max() > 0.0
    np.testing.assert_array_less(moved, erosion + deposition + 1e-3)
    # Rain falls from above: the top wears, the underside (where only water running round the
    # rock reaches) barely.
    below = before[:, 2] < 8.0 - 5.0
    above = before[:, 2] > 8.0 + 3.0
    assert moved[below].mean() < 0.1 * moved[above].mean(), (moved[below].mean(), moved[above].mean())
    report = json.loads(rock[erosion_build.REPORT_PROPERTY])
    assert report["balanced"] and report["contacts"] > 0


def test_mesh_surface_refuses_an_inside_out_mesh(atoll):
    rock = _rock("Inside Out")
    rock.data.flip_normals()
    before = _snapshot()
    with pytest.raises(RuntimeError, match="inside out"):
        bpy.ops.atoll.erode(terrain="MESH", preset="rain", particles=20, iterations=1)
    assert _snapshot() == before


def test_a_source_placed_at_the_cursor_or_an_empty_releases_the_particles_there(island, atoll):
    """River on the island with its source at the 3D cursor: the run's emitter is there and the
    erosion gathers around it, not around where the scaled preset puts its source; an Empty does
    the same; a preset without a source refuses the option, naming why."""
    grid = _api_inputs(island, atoll)
    ny, nx = grid.height.shape
    xs = grid.origin[0] + np.arange(nx) * grid.cell_size[0]
    ys = grid.origin[1] + np.arange(ny) * grid.cell_size[1]
    # a point on the land, on the side away from the preset's source (x = 8 % of the terrain)
    j, i = np.unravel_index(np.argmax(np.where(xs[None, :] > np.median(xs), grid.height, -np.inf)), grid.height.shape)
    target = (float(xs[i]), float(ys[j]), float(grid.height[j, i]))
    bpy.context.scene.cursor.location = target
    assert bpy.ops.atoll.erode(preset="river", particles=30, iterations=2, source_at="CURSOR", result_mode="NEW") == {"FINISHED"}
    eroded = bpy.data.objects[f"{island.name} Eroded"]
    emitter = json.loads(eroded[erosion_build.EROSION_PROPERTY])["erosion"]["emitter"]
    assert emitter["kind"] == "source" and emitter["position"] == pytest.approx(list(target), abs=1e-3)
    change = mesh_attribute(eroded.data, "erosion", np.float32) + mesh_attribute(eroded.data, "deposition", np.float32)
    points = world_vertices(eroded)
    centre = (points[:, :2] * change[:, None]).sum(axis=0) / change.sum()
    preset_source = np.array(
        atoll.erosion_scale.scale_preset(atoll.erosion_preset("river"), *_bounds(grid), grid_terrain=True).section["emitter"][
            "position"
        ][:2]
    )
    assert np.linalg.norm(centre - target[:2]) < 0.5 * np.linalg.norm(preset_source - np.array(target[:2]))

    empty = bpy.data.objects.new("Spring", None)
    bpy.context.scene.collection.objects.link(empty)
    empty.location = target
    _activate(island)
    assert bpy.ops.atoll.erode(
        preset="river", particles=30, iterations=1, source_at="OBJECT", source_object="Spring", result_mode="NEW"
    ) == {"FINISHED"}
    emitter = json.loads(bpy.data.objects[f"{island.name} Eroded"][erosion_build.EROSION_PROPERTY])["erosion"]["emitter"]
    assert emitter["position"] == pytest.approx(list(target), abs=1e-3)

    _activate(island)
    with pytest.raises(RuntimeError, match="from no single source"):
        bpy.ops.atoll.erode(preset="rain", particles=30, iterations=1, source_at="CURSOR")
    with pytest.raises(RuntimeError, match="Source Object 'Nowhere' does not exist"):
        bpy.ops.atoll.erode(preset="river", particles=30, iterations=1, source_at="OBJECT", source_object="Nowhere")


def _bounds(grid):
    ny, nx = grid.height.shape
    low = (grid.origin[0], grid.origin[1], float(grid.height.min()))
    high = (low[0] + (nx - 1) * grid.cell_size[0], low[1] + (ny - 1) * grid.cell_size[1], float(grid.height.max()))
    return low, high
