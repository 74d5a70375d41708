"""Erode on an artist's terrain: presets scaled to the mesh, the radius checks, the inside-out guard,
voxel overrides on a mesh, the net change attribute, the balance line, the eroded Volume's look."""

import json

import bpy
import numpy as np
import pytest
from gp_tools import activate as _activate
from gp_tools import mesh_attribute, world_vertices

from addon import erosion_build, scene_build


def _icosphere(radius, subdivisions=2):
    """Blender's default icosphere (subdivisions 2), of *radius* m, active."""
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=subdivisions, radius=radius)
    return _activate(bpy.context.active_object)


def _volume(obj):
    """Signed volume of a mesh's world triangles [m³] (divergence theorem), computed here."""
    v = world_vertices(obj)
    mesh = obj.data
    mesh.calc_loop_triangles()
    t = np.zeros(len(mesh.loop_triangles) * 3, dtype=np.int64)
    mesh.loop_triangles.foreach_get("vertices", t)
    a, b, c = (v[t.reshape(-1, 3)[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def _snapshot():
    data = bpy.data
    state = {kind: sorted(b.name for b in getattr(data, kind)) for kind in ("objects", "meshes", "volumes", "materials")}
    state["positions"] = {o.name: world_vertices(o).round(6).tobytes() for o in data.objects if o.type == "MESH"}
    state["balance"] = bpy.context.scene.atoll_erosion.last_balance
    return state


@pytest.mark.parametrize("radius", [1.0, 50.0])
def test_the_default_preset_on_an_icosphere_leaves_it_whole(radius):
    """Mesh Surface with the default preset: the preset scaled to the sphere, no vertex moves by more
    than a small fraction of its radius and it keeps its volume (was: 7.4 m on the 1 m sphere)."""
    sphere = _icosphere(radius)
    before, volume = world_vertices(sphere), _volume(sphere)
    assert bpy.ops.atoll.erode(terrain="MESH") == {"FINISHED"}
    moved = np.linalg.norm(world_vertices(sphere) - before, axis=1)
    assert moved.max() < 0.05 * radius
    assert _volume(sphere) > 0.9 * volume
    stored = json.loads(sphere[erosion_build.EROSION_PROPERTY])["erosion"]
    assert stored["particle"]["radius"] == pytest.approx(20.0 * 2.0 * radius / 2000.0, rel=1e-3)


def test_an_unscaled_radius_larger_than_the_mesh_is_refused():
    sphere = _icosphere(1.0)
    before = _snapshot()
    with pytest.raises(RuntimeError, match="Particle radius 20 m is .* % of the terrain"):
        bpy.ops.atoll.erode(terrain="MESH", scale_to_terrain=False)
    assert _snapshot() == before
    # a radius of a fifth of the sphere runs, with a warning in the result
    assert bpy.ops.atoll.erode(terrain="MESH", scale_to_terrain=False, particle_radius=0.4, particles=20, iterations=1) == {
        "FINISHED"
    }
    warnings = json.loads(sphere[erosion_build.WARNINGS_PROPERTY])
    assert any("% of the terrain's smaller side" in w for w in warnings)


def test_a_result_turned_inside_out_is_refused(monkeypatch):
    """The guard on the Python side: a run whose mesh comes back inside out changes nothing."""
    import atoll

    _icosphere(5.0)
    erode = atoll.erode

    class InsideOut:
        """The engine's result with every vertex moved through the origin."""

        def __init__(self, result):
            self.result = result
            self.mesh_vertices = -np.asarray(result.mesh_vertices)

        def __getattr__(self, name):
            return getattr(self.result, name)

    def inside_out(*args, **kwargs):
        return InsideOut(erode(*args, **kwargs))

    monkeypatch.setattr(atoll, "erode", inside_out)
    before = _snapshot()
    with pytest.raises(RuntimeError, match="inside out"):
        bpy.ops.atoll.erode(terrain="MESH", particles=20, iterations=1)
    assert _snapshot() == before


def test_a_run_that_erodes_nothing_is_warned_about():
    sphere = _icosphere(10.0, subdivisions=3)
    assert bpy.ops.atoll.erode(terrain="MESH", particles=20, iterations=1, erosion_factor=0.0) == {"FINISHED"}
    warnings = json.loads(sphere[erosion_build.WARNINGS_PROPERTY])
    assert any(w.startswith("The run eroded nothing") for w in warnings)


def test_the_net_change_is_deposition_minus_erosion():
    sphere = _icosphere(10.0, subdivisions=4)
    before = world_vertices(sphere)
    assert bpy.ops.atoll.erode(terrain="MESH", particles=200, iterations=2) == {"FINISHED"}
    mesh = sphere.data
    net = mesh_attribute(mesh, "net_change", np.float32)
    erosion, deposition = mesh_attribute(mesh, "erosion", np.float32), mesh_attribute(mesh, "deposition", np.float32)
    np.testing.assert_array_equal(net, deposition - erosion)
    assert net.min() < 0.0
    # measured independently: a vertex's signed move along the outward direction is at most its net change's size
    moved = np.linalg.norm(world_vertices(sphere) - before, axis=1)
    np.testing.assert_array_less(moved, erosion + deposition + 1e-4)
    kinds = {a.name: (a.data_type, a.domain) for a in mesh.attributes}
    assert kinds["net_change"] == ("FLOAT", "POINT")


def test_the_balance_line_says_what_was_not_applied(atoll):
    _icosphere(10.0, subdivisions=3)
    assert bpy.ops.atoll.erode(terrain="MESH", particles=50, iterations=1) == {"FINISHED"}
    balance = bpy.context.scene.atoll_erosion.last_balance
    assert "not applied" in balance
    report = json.loads(bpy.context.active_object[erosion_build.REPORT_PROPERTY])
    assert ("carried in at emission" in balance) == ("emitted" in report)


@pytest.fixture
def island(sketch_object):
    assert bpy.ops.atoll.island_from_sketch(resolution=32) == {"FINISHED"}
    return _activate(bpy.data.objects[scene_build.ISLAND_NAME])


def _voxel_size(volume_object):
    grid = volume_object.data.grids["density"]
    return float(np.array(grid.matrix_object)[0, 0])


def test_cell_size_and_cells_set_the_voxels_of_a_mesh(island, atoll):
    """The voxel overrides work on a mesh: the Volume's voxels are the size asked for."""
    run = {"preset": "coastal", "particles": 20, "iterations": 1, "result_mode": "NEW"}
    for cell_size in (40.0, 90.0):
        _activate(island)
        assert bpy.ops.atoll.erode(overrides=json.dumps({"terrain": {"cell_size": cell_size}}), **run) == {"FINISHED"}
        volume = bpy.data.objects[f"{island.name} Volume"]
        assert volume.data.grids.load()
        assert _voxel_size(volume) == pytest.approx(cell_size, rel=1e-4)
    _activate(island)
    assert bpy.ops.atoll.erode(overrides=json.dumps({"terrain": {"cells": [12, 12, 8]}}), **run) == {"FINISHED"}
    volume = bpy.data.objects[f"{island.name} Volume"]
    assert volume.data.grids.load()
    side = max(island.dimensions[0], island.dimensions[1])
    assert _voxel_size(volume) == pytest.approx(side / 11.0, rel=1e-3)
    # without overrides: the preset's voxels scaled to the island (coastal: 100 columns of 10 m)
    _activate(island)
    assert bpy.ops.atoll.erode(**run) == {"FINISHED"}
    volume = bpy.data.objects[f"{island.name} Volume"]
    assert volume.data.grids.load()
    assert _voxel_size(volume) == pytest.approx(10.0 * side / 1000.0, rel=1e-3)


def test_the_volume_is_hidden_from_render_and_its_surface_renders(island):
    assert bpy.ops.atoll.erode(preset="coastal", particles=20, iterations=1, result_mode="NEW") == {"FINISHED"}
    volume = bpy.data.objects[f"{island.name} Volume"]
    surface = bpy.data.objects[f"{island.name} Eroded"]
    assert volume.hide_render and not surface.hide_render
    assert surface.active_material is not None and surface.active_material.name == scene_build.ISLAND_MATERIAL_NAME
    material = volume.active_material
    shell = next(n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeMapRange")
    assert shell.inputs["From Min"].default_value < 0.5 < shell.inputs["From Max"].default_value
    attribute = next(n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeAttribute")
    assert attribute.attribute_name == "density"
    # an artist who turns it on keeps that choice on the next run
    volume.hide_render = False
    _activate(island)
    assert bpy.ops.atoll.erode(preset="coastal", particles=20, iterations=1, result_mode="NEW") == {"FINISHED"}
    assert not bpy.data.objects[f"{island.name} Volume"].hide_render
