"""Vertical exaggeration of the preview: a modifier scales what the artist sees about the water
level; the meshes, Erode and the readers keep the real heights (addon/exaggeration.py)."""

import bpy
import numpy as np
import pytest
from gp_tools import activate, world_vertices

from addon import erosion_build, exaggeration, scene_build

RAIN = {"preset": "rain", "particles": 200, "iterations": 2}


def _evaluated_z(obj):
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    try:
        co = np.zeros(len(mesh.vertices) * 3, dtype=np.float32)
        mesh.vertices.foreach_get("co", co)
    finally:
        evaluated.to_mesh_clear()
    return co.reshape(-1, 3)[:, 2].astype(np.float64)


def _island():
    assert bpy.ops.atoll.island_from_sketch(resolution=48) == {"FINISHED"}
    return activate(bpy.data.objects[scene_build.ISLAND_NAME])


def test_the_preview_is_scaled_about_the_water_level_and_the_mesh_is_not(sketch_object):
    island = _island()
    water = bpy.data.objects[scene_build.WATER_NAME]
    real = world_vertices(island)[:, 2].copy()
    settings = bpy.context.scene.atoll
    settings.water_level = 2.0
    settings.vertical_exaggeration = 3.0
    for obj in (island, water):
        assert obj.modifiers[-1].name == exaggeration.MODIFIER_NAME
    np.testing.assert_allclose(_evaluated_z(island), 2.0 + 3.0 * (real - 2.0), atol=1e-3)
    np.testing.assert_array_equal(world_vertices(island)[:, 2], real)
    # The water column looks as deep as the data says: its absorption per metre is divided by 3.
    absorption = bpy.data.materials[scene_build.WATER_MATERIAL_NAME].node_tree.nodes["Water Absorption"]
    assert absorption.inputs["Density"].default_value == pytest.approx(scene_build.water_volume_settings(3.0)["density"])
    assert scene_build.edited_by_artist(scene_build.WATER_MATERIAL_NAME) is None
    # Readers that take the terrain after its modifiers get the real heights back.
    vertices, _ = erosion_build.evaluated_triangles(bpy.context, island)
    np.testing.assert_allclose(vertices[:, 2], real, atol=1e-3)
    settings.vertical_exaggeration = 1.0
    assert exaggeration.MODIFIER_NAME not in island.modifiers
    np.testing.assert_allclose(_evaluated_z(island), real, atol=1e-6)


def test_a_rebuilt_island_keeps_the_exaggeration(sketch_object):
    _island()
    bpy.context.scene.atoll.vertical_exaggeration = 4.0
    island = _island()
    assert island.modifiers[-1].name == exaggeration.MODIFIER_NAME
    assert exaggeration.factor_of(island)[0] == pytest.approx(4.0)
    assert len([m for m in island.modifiers if m.name.startswith(exaggeration.MODIFIER_NAME)]) == 1


def test_erosion_does_not_depend_on_the_exaggeration(sketch_object):
    results = []
    for factor in (1.0, 5.0):
        assert bpy.ops.atoll.island_from_sketch(resolution=48, reapply_erosions=False) == {"FINISHED"}
        island = activate(bpy.data.objects[scene_build.ISLAND_NAME])
        before = world_vertices(island)[:, 2].copy()
        bpy.context.scene.atoll.vertical_exaggeration = factor
        assert bpy.ops.atoll.erode(**RAIN) == {"FINISHED"}
        eroded = bpy.context.view_layer.objects.active
        results.append(world_vertices(eroded)[:, 2].copy())
        assert exaggeration.factor_of(eroded)[0] == pytest.approx(factor)
        bpy.context.scene.atoll.vertical_exaggeration = 1.0
    np.testing.assert_array_equal(results[0], results[1])
    assert np.abs(results[0] - before).max() > 0.1  # the rain did erode
