"""Island from Sketch: the mesh, its attributes, materials and water, compared with the API."""

import json
import types

import bpy
import numpy as np
import pytest
from gp_tools import activate, mesh_attribute, world_vertices

from addon import engine, erosion_build, scene_build, sketch
from addon.ui import ops, props

RES = 64


def _run(**kwargs):
    kwargs.setdefault("resolution", RES)
    assert bpy.ops.atoll.island_from_sketch(**kwargs) == {"FINISHED"}
    return bpy.data.objects[scene_build.ISLAND_NAME]


def test_operator_and_api_give_the_same_arrays(sketch_object, atoll):
    island_obj = _run(water_level=0.5)
    stored = json.loads(island_obj[scene_build.SCENE_PROPERTY])

    # The scene the add-on's reader builds from the sketch and the sidebar values ...
    values = props.parameter_values(bpy.context.scene.atoll)
    values.update(resolution=RES, water_level=0.5)
    scene = sketch.scene_from_sketch(sketch_object, values, atoll.default_scene())
    assert json.loads(json.dumps(scene)) == stored

    # ... through the API gives what the operator put into the mesh.
    island = atoll.generate_island(scene)
    ny, nx = island.height.shape
    assert (nx, ny) == (RES, RES)
    mesh = island_obj.data
    assert len(mesh.vertices) == nx * ny
    assert len(mesh.polygons) == (nx - 1) * (ny - 1)
    np.testing.assert_allclose(mesh_attribute(mesh, "height", np.float32), island.height.ravel(), rtol=0, atol=0)
    np.testing.assert_array_equal(mesh_attribute(mesh, "region", np.int32), island.regions.ravel().astype(np.int32))
    np.testing.assert_allclose(mesh_attribute(mesh, "coral", np.float32), island.coral.ravel(), rtol=0, atol=0)
    np.testing.assert_allclose(mesh_attribute(mesh, "xtilde", np.float32), island.xtilde.ravel(), rtol=0, atol=0)
    vertices, quads = atoll.heightfield_mesh(island)
    np.testing.assert_allclose(world_vertices(island_obj), vertices, rtol=0, atol=1e-3)
    loops = np.zeros(len(mesh.loops), dtype=np.int32)
    mesh.loops.foreach_get("vertex_index", loops)
    np.testing.assert_array_equal(loops.reshape(-1, 4), quads)


def test_attributes_have_the_documented_types(sketch_object):
    mesh = _run().data
    kinds = {a.name: (a.data_type, a.domain) for a in mesh.attributes if not a.name.startswith(".")}
    assert kinds["height"] == ("FLOAT", "POINT")
    assert kinds["region"] == ("INT", "POINT")
    assert kinds["coral"] == ("FLOAT", "POINT")
    assert kinds["xtilde"] == ("FLOAT", "POINT")
    smooth = np.zeros(len(mesh.polygons), dtype=bool)
    mesh.polygons.foreach_get("use_smooth", smooth)
    assert smooth.all()
    assert mesh.validate(verbose=False) is False, "mesh needed repairs"


def test_region_ids_are_the_documented_ones(sketch_object, atoll):
    regions = mesh_attribute(_run().data, "region", np.int32)
    assert regions.min() >= 0 and regions.max() < len(atoll.REGIONS)
    assert set(np.unique(regions)) >= {atoll.REGIONS.index("island"), atoll.REGIONS.index("abyss")}


def test_island_material_reads_the_attributes(sketch_object, atoll):
    island_obj = _run()
    material = island_obj.active_material
    assert material is not None and material.name == scene_build.ISLAND_MATERIAL_NAME
    tree = material.node_tree
    attribute_nodes = [n for n in tree.nodes if n.bl_idname == "ShaderNodeAttribute"]
    read = {n.attribute_name for n in attribute_nodes if n.attribute_type == "GEOMETRY"}
    assert {"xtilde", "coral", "height"} <= read
    linked = {link.from_node.attribute_name for link in tree.links if link.from_node in attribute_nodes}
    assert {"xtilde", "coral", "height"} <= linked
    # the label stays on the mesh, but colours follow the continuous x̃ (no stair-steps)
    assert "region" in island_obj.data.attributes
    assert "region" not in linked
    output = next(n for n in tree.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    assert output.inputs["Surface"].is_linked


def test_island_colours_blend_along_xtilde(sketch_object, atoll):
    material = _run().active_material
    ramp = next(n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeValToRGB")
    assert ramp.color_ramp.interpolation == "LINEAR"
    # x̃ feeds the ramp through x̃ / XTILDE_RAMP_MAX
    divide = ramp.inputs["Fac"].links[0].from_node
    assert divide.operation == "DIVIDE" and divide.inputs[1].default_value == scene_build.XTILDE_RAMP_MAX
    assert divide.inputs[0].links[0].from_node.attribute_name == "xtilde"

    def colour(x):
        return np.array(ramp.color_ramp.evaluate(x / scene_build.XTILDE_RAMP_MAX)[:3])

    crest = 3.0 + atoll.default_scene()["island"]["coral"]["crest_start"]
    bands = scene_build.band_stops(crest - 3.0)
    assert [name for name, _, _ in bands] == list(atoll.REGIONS)
    assert bands[4][1] == crest
    blend = scene_build.BAND_BLEND
    for name, low, high in bands:
        expected = atoll.REGION_COLOURS[name]
        # each band holds its region's colour except within BAND_BLEND of its edges
        for x in np.linspace(low + blend + 1e-4, min(high, 7.0) - blend - 1e-4, 5):
            np.testing.assert_allclose(colour(x), expected, atol=1e-5, err_msg=f"{name} at x̃ = {x}")
    for (a, _, edge), (b, _, _) in zip(bands, bands[1:], strict=False):
        # ... and blends linearly into the next one across the edge
        np.testing.assert_allclose(
            colour(edge), (np.array(atoll.REGION_COLOURS[a]) + atoll.REGION_COLOURS[b]) / 2, atol=1e-4, err_msg=f"{a} | {b}"
        )


def test_island_material_follows_crest_start(sketch_object, atoll):
    material = _run(crest_start=0.3).active_material
    ramp = next(n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeValToRGB")
    evaluate = lambda x: ramp.color_ramp.evaluate(x / scene_build.XTILDE_RAMP_MAX)[:3]  # noqa: E731
    np.testing.assert_allclose(evaluate(3.15), atoll.REGION_COLOURS["back_reef"], atol=1e-5)
    np.testing.assert_allclose(evaluate(3.5), atoll.REGION_COLOURS["reef_crest"], atol=1e-5)


def test_island_material_is_deterministic(sketch_object):
    def signature():
        tree = _run().active_material.node_tree
        nodes = sorted((n.bl_idname, n.label, tuple(round(c, 3) for c in n.location)) for n in tree.nodes)
        links = sorted((l.from_node.name, l.from_socket.identifier, l.to_node.name, l.to_socket.identifier) for l in tree.links)
        return nodes, links

    assert signature() == signature()


def test_water_plane_sits_at_the_water_level_and_covers_the_terrain(sketch_object):
    island_obj = _run(water_level=2.5)
    water = bpy.data.objects[scene_build.WATER_NAME]
    corners = world_vertices(water)
    assert len(corners) == 4
    np.testing.assert_allclose(corners[:, 2], 2.5, atol=1e-5)
    terrain = world_vertices(island_obj)
    assert corners[:, 0].min() <= terrain[:, 0].min() + 1e-3 and corners[:, 0].max() >= terrain[:, 0].max() - 1e-3
    assert corners[:, 1].min() <= terrain[:, 1].min() + 1e-3 and corners[:, 1].max() >= terrain[:, 1].max() - 1e-3
    material = water.active_material
    assert material.name == scene_build.WATER_MATERIAL_NAME
    bsdf = next(n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")
    assert bsdf.inputs["Transmission Weight"].default_value == 1.0
    assert abs(bsdf.inputs["IOR"].default_value - 1.33) < 1e-6
    assert bsdf.inputs["Roughness"].default_value <= 0.05
    collection = bpy.data.collections[scene_build.COLLECTION_NAME]
    assert {island_obj.name, water.name} <= set(collection.objects.keys())


def test_water_is_a_slab_with_an_absorbing_volume(sketch_object):
    island_obj = _run(water_level=1.0)
    water = bpy.data.objects[scene_build.WATER_NAME]
    tree = water.active_material.node_tree
    output = next(n for n in tree.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    assert output.inputs["Volume"].is_linked
    absorption = next(n for n in tree.nodes if n.bl_idname == "ShaderNodeVolumeAbsorption")
    sigma = (1.0 - np.array(absorption.inputs["Color"].default_value[:3])) * absorption.inputs["Density"].default_value
    np.testing.assert_allclose(sigma, scene_build.WATER_ABSORPTION, rtol=1e-5)
    assert sigma[0] > sigma[1] > sigma[2] > 0.0, "water absorbs red most, blue least"
    # the plane (4 vertices, the data) becomes a slab reaching below the deepest ground
    modifiers = [m for m in water.modifiers if m.type == "SOLIDIFY"]
    assert len(modifiers) == 1
    lowest = world_vertices(island_obj)[:, 2].min()
    evaluated_object = water.evaluated_get(bpy.context.evaluated_depsgraph_get())
    z = np.array([v.co.z for v in evaluated_object.to_mesh().vertices])
    evaluated_object.to_mesh_clear()
    assert abs(z.max() - 1.0) < 1e-5 and z.min() < lowest
    assert water.visible_shadow, "shadow rays must reach the volume (the surface is transparent to them)"
    _run(water_level=1.0)
    assert len([m for m in water.modifiers if m.type == "SOLIDIFY"]) == 1, "re-running piles up modifiers"


def test_a_display_z_scale_keeps_the_water_as_deep(sketch_object):
    _run()
    water = bpy.data.objects[scene_build.WATER_NAME]
    material = water.active_material
    absorption = material.node_tree.nodes["Water Absorption"]
    density = absorption.inputs["Density"].default_value
    scene_build.set_water_vertical_scale(material, 3.0)
    assert abs(absorption.inputs["Density"].default_value - density / 3.0) < 1e-6
    scene_build.set_water_vertical_scale(material, 1.0)
    assert abs(absorption.inputs["Density"].default_value - density) < 1e-6


def test_rerunning_replaces_instead_of_piling_up(sketch_object):
    _run()
    counts = (len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.materials), len(bpy.data.collections))
    island_obj = bpy.data.objects[scene_build.ISLAND_NAME]
    for _ in range(3):
        assert _run() == island_obj
    assert (len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.materials), len(bpy.data.collections)) == counts
    assert island_obj.data.name == scene_build.ISLAND_NAME
    assert all(m.users > 0 for m in bpy.data.meshes), "orphan meshes accumulate"


def test_redo_with_another_resolution_changes_the_vertex_count(sketch_object):
    # Background bpy has no window for ed.undo/redo_last; a redo is the operator run
    # again with changed properties on the same sketch, which is what we check.
    assert len(_run(resolution=32).data.vertices) == 32 * 32
    assert len(_run(resolution=48).data.vertices) == 48 * 48
    assert len([o for o in bpy.data.objects if o.name.startswith(scene_build.ISLAND_NAME)]) == 1


def test_operators_are_undoable():
    for operator in ops.CLASSES[:2]:
        assert {"REGISTER", "UNDO"} <= operator.bl_options


def test_exec_takes_the_sidebar_values(sketch_object):
    bpy.context.scene.atoll.resolution = 24
    bpy.context.scene.atoll.water_level = -1.0
    assert bpy.ops.atoll.island_from_sketch() == {"FINISHED"}
    island_obj = bpy.data.objects[scene_build.ISLAND_NAME]
    assert len(island_obj.data.vertices) == 24 * 24
    assert json.loads(island_obj[scene_build.SCENE_PROPERTY])["island"]["water_level"] == -1.0
    assert bpy.context.scene.atoll.last_stats.startswith("24×24")


def test_invoke_copies_the_sidebar_values(sketch_object):
    bpy.context.scene.atoll.resolution = 20
    assert bpy.ops.atoll.island_from_sketch("INVOKE_DEFAULT") == {"FINISHED"}
    assert len(bpy.data.objects[scene_build.ISLAND_NAME].data.vertices) == 20 * 20


def test_explicit_properties_win_over_the_sidebar(sketch_object):
    bpy.context.scene.atoll.resolution = 20
    assert len(_run(resolution=28).data.vertices) == 28 * 28
    assert bpy.ops.atoll.island_from_sketch("INVOKE_DEFAULT", resolution=30) == {"FINISHED"}
    assert len(bpy.data.objects[scene_build.ISLAND_NAME].data.vertices) == 30 * 30


def test_operator_does_not_start_from_its_last_values(sketch_object):
    # A button press must take the sidebar's values, not the previous call's.
    assert len(_run(resolution=28).data.vertices) == 28 * 28
    bpy.context.scene.atoll.resolution = 20
    assert bpy.ops.atoll.island_from_sketch("INVOKE_DEFAULT") == {"FINISHED"}
    assert len(bpy.data.objects[scene_build.ISLAND_NAME].data.vertices) == 20 * 20
    rna = bpy.ops.atoll.island_from_sketch.get_rna_type()
    assert all(rna.properties[name].is_skip_save for name in props.PARAMETER_NAMES)


def test_stored_scene_regenerates_the_same_island(sketch_object, atoll):
    island_obj = _run()
    again = atoll.generate_island(scene_build.stored_scene(island_obj))
    np.testing.assert_array_equal(mesh_attribute(island_obj.data, "height", np.float32), again.height.ravel())


def test_active_sketch_wins_over_the_named_one(sketch_object, atoll):
    assert bpy.ops.atoll.new_island_sketch() == {"FINISHED"}
    second = bpy.context.active_object
    assert second.name != sketch_object.name
    second.location.x = 25.0
    bpy.context.view_layer.update()
    island_obj = _run()
    rings = json.loads(island_obj[scene_build.SCENE_PROPERTY])["island"]["rings"]
    expected = np.asarray(atoll.default_scene()["island"]["rings"][0]["points"]) + [25.0, 0.0]
    np.testing.assert_allclose(rings[0]["points"], expected, atol=1e-3)


def test_export_writes_the_terrain_files(sketch_object, tmp_path):
    _run()
    assert bpy.ops.atoll.export_island(directory=str(tmp_path), stem="demo") == {"FINISHED"}
    for extension in ("exr", "png", "ply"):
        assert (tmp_path / f"demo.{extension}").exists()


def _ply_heights(path):
    """The z of every vertex of a binary little-endian PLY written by Atoll, read by its header."""
    data = path.read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    lines = data[:end].decode().splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith("element vertex"))
    count = int(lines[start].split()[2])
    sizes = {"float": "<f4", "uchar": "u1", "int": "<i4", "uint": "<u4"}
    fields = []
    for line in lines[start + 1 :]:
        if not line.startswith("property "):
            break
        _, kind, name = line.split()
        fields.append((name, sizes[kind]))
    return np.frombuffer(data, dtype=np.dtype(fields), count=count, offset=end)["z"]


def test_export_writes_what_the_scene_holds_after_an_erode(sketch_object, tmp_path):
    """Export after Erode writes the eroded heights (the mesh's own), not the island regenerated
    from its sketch; unchanged, it writes the engine's island as before."""
    island = _run()
    assert bpy.ops.atoll.export_island(directory=str(tmp_path), stem="before") == {"FINISHED"}
    generated = _ply_heights(tmp_path / "before.ply")
    np.testing.assert_array_equal(generated, mesh_attribute(island.data, "height", np.float32))
    activate(island)
    assert bpy.ops.atoll.erode(preset="rain", particles=200, iterations=2) == {"FINISHED"}
    eroded = world_vertices(island)[:, 2]
    assert np.abs(eroded - generated).max() > 0.1  # the erosion changed the terrain
    assert bpy.ops.atoll.export_island(directory=str(tmp_path), stem="after") == {"FINISHED"}
    np.testing.assert_allclose(_ply_heights(tmp_path / "after.ply"), eroded, rtol=0, atol=1e-4)


def test_export_writes_the_data_maps_of_the_eroded_island(sketch_object, tmp_path):
    island = _run()
    activate(island)
    assert bpy.ops.atoll.erode(preset="rain", particles=200, iterations=2) == {"FINISHED"}
    assert bpy.ops.atoll.export_island(directory=str(tmp_path), stem="maps") == {"FINISHED"}
    sidecar = json.loads((tmp_path / "maps.maps.json").read_text())
    files = sidecar["files"]
    heights = world_vertices(island)[:, 2]
    assert sidecar["height"]["min"] == pytest.approx(heights.min(), abs=1e-3)
    assert sidecar["height"]["max"] == pytest.approx(heights.max(), abs=1e-3)
    # The erosion and sediment maps are the mesh's own attributes, scaled by their maxima.
    for name, attribute in (("erosion", "erosion"), ("sediment", "deposition")):
        assert files[name]["range"][1] == pytest.approx(mesh_attribute(island.data, attribute, np.float32).max(), rel=1e-6)
        assert (tmp_path / files[name]["file"]).exists()
    regions = set(np.unique(mesh_attribute(island.data, "region", np.int32)))
    atoll = engine.get()
    assert {k for k in files if k.startswith("mask_")} == {f"mask_{atoll.REGIONS[r]}" for r in regions}
    for key in ("height_exr", "height_png", "change", "flow", "layers"):
        assert (tmp_path / files[key]["file"]).exists(), key
    # Without the option, only the terrain files.
    assert bpy.ops.atoll.export_island(directory=str(tmp_path / "plain"), stem="maps", maps=False) == {"FINISHED"}
    assert sorted(p.name for p in (tmp_path / "plain").iterdir()) == ["maps.exr", "maps.ply", "maps.png"]


def _float_limits():
    """(name, hard min, hard max) of every float island parameter of the sidebar."""
    rna = bpy.context.scene.atoll.bl_rna.properties
    return [(n, rna[n].hard_min, rna[n].hard_max) for n in props.PARAMETER_NAMES if rna[n].type == "FLOAT"]


def test_every_value_the_sidebar_offers_is_one_the_engine_takes(sketch_object):
    """The sidebar's ranges are the engine's: each float parameter at either end of its range
    (the others at their defaults) gives an island, none a refusal."""
    for name, low, high in _float_limits():
        for value in (low, high):
            kwargs = {name: value}
            if name in props.REEF_DEPTHS:  # within the photic depth, as the sidebar keeps it
                kwargs["photic_depth"] = max(value, props.ISLAND_DEFAULTS["photic_depth"])
            assert bpy.ops.atoll.island_from_sketch(resolution=24, **kwargs) == {"FINISHED"}, (name, value)


def test_ranges_refuse_what_the_engine_refuses():
    """The values the engine refuses lie outside the sidebar's ranges."""
    limits = {name: (low, high) for name, low, high in _float_limits()}
    assert limits["crest_start"][0] > 0.0 and limits["crest_start"][1] < 1.0  # strictly inside the reef band
    assert limits["smoothness"][0] > 0.0
    assert limits["photic_depth"][1] == 1.0e4


def test_the_reef_depths_stay_within_the_photic_depth(sketch_object):
    """Moving a reef depth past the photic depth moves the photic depth with it, and the other
    way round, so that no combination the sidebar shows is refused."""
    settings = bpy.context.scene.atoll
    settings.lagoon_depth = 45.0
    assert settings.photic_depth == 45.0
    settings.photic_depth = 2.0
    assert (settings.lagoon_depth, settings.back_reef_depth, settings.crest_depth) == (2.0, 2.0, 0.5)
    settings.photic_depth = 0.0
    assert (settings.lagoon_depth, settings.back_reef_depth, settings.crest_depth) == (0.0, 0.0, 0.0)
    assert bpy.ops.atoll.island_from_sketch(resolution=24) == {"FINISHED"}
    # In the redo panel's operator too: a lagoon at 80 m deepens the photic zone to 80 m.
    assert bpy.ops.atoll.island_from_sketch(resolution=24, lagoon_depth=80.0) == {"FINISHED"}
    stored = json.loads(bpy.data.objects[scene_build.ISLAND_NAME][scene_build.SCENE_PROPERTY])
    coral = stored["island"]["coral"]
    assert coral["lagoon_depth"] == 80.0 and coral["photic_depth"] >= 80.0


def _depth_fade(material):
    """The photic depth the island material's "Depth fade" node maps to [m]."""
    node = next(n for n in material.node_tree.nodes if n.label == "Depth fade")
    return node.inputs["From Max"].default_value


def test_a_rerun_keeps_the_artists_object_modifiers_and_materials(sketch_object):
    """A re-run updates the island in place: the artist's name, modifier and own material stay,
    and the sketch's island is found again under its new name (no duplicate)."""
    island = _run()
    island.name = "My Reef"
    island.modifiers.new("Subdivide", "SUBSURF")
    mine = bpy.data.materials.new("Artist Rock")
    island.data.materials[0] = mine
    island.data.materials.append(bpy.data.materials[scene_build.ISLAND_MATERIAL_NAME])
    islands_before = {o.name for o in bpy.data.objects if o.type == "MESH"}
    assert bpy.ops.atoll.island_from_sketch(resolution=RES, water_level=2.0) == {"FINISHED"}
    again = bpy.data.objects["My Reef"]
    assert again == island and bpy.data.objects.get(scene_build.ISLAND_NAME) is None
    assert {o.name for o in bpy.data.objects if o.type == "MESH"} == islands_before  # nothing new
    assert again.modifiers.keys() == ["Subdivide"]
    assert [m.name for m in again.data.materials] == ["Artist Rock", scene_build.ISLAND_MATERIAL_NAME]
    assert json.loads(again[scene_build.SCENE_PROPERTY])["island"]["water_level"] == 2.0
    # the water plane too: renamed, it is still the one updated
    water = bpy.data.objects[scene_build.WATER_NAME]
    water.name = "My Sea"
    assert bpy.ops.atoll.island_from_sketch(resolution=RES, water_level=3.0) == {"FINISHED"}
    assert bpy.data.objects.get(scene_build.WATER_NAME) is None
    assert bpy.data.objects["My Sea"].data.vertices[0].co.z == 3.0


def test_the_atoll_material_follows_the_values_unless_the_artist_edited_it(sketch_object):
    """Unedited, the Atoll material is rebuilt with the new values (the photic depth it fades to);
    once the artist changed one of its nodes, a re-run keeps it exactly as they left it."""
    island = _run(photic_depth=30.0)
    material = island.data.materials[0]
    assert _depth_fade(material) == 30.0
    _run(photic_depth=40.0)
    assert _depth_fade(material) == 40.0
    bsdf = next(n for n in material.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Roughness"].default_value = 0.123
    nodes = len(material.node_tree.nodes)
    _run(photic_depth=50.0)
    assert island.data.materials[0] == material
    assert bsdf.inputs["Roughness"].default_value == pytest.approx(0.123)
    assert len(material.node_tree.nodes) == nodes and _depth_fade(material) == 40.0


def test_a_redo_panel_tweak_is_what_the_next_button_press_starts_from(sketch_object):
    """The redo panel sets the operator's own values; the sidebar takes them on success, so the
    next press of the button (which starts from the sidebar) keeps the tweak."""
    _run()
    assert bpy.ops.atoll.island_from_sketch(resolution=RES, lagoon_depth=9.0, subsidence=0.45) == {"FINISHED"}  # a redo
    settings = bpy.context.scene.atoll
    assert (settings.lagoon_depth, settings.subsidence) == pytest.approx((9.0, 0.45))
    assert bpy.ops.atoll.island_from_sketch() == {"FINISHED"}  # a button press: no value set
    stored = json.loads(bpy.data.objects[scene_build.ISLAND_NAME][scene_build.SCENE_PROPERTY])["island"]
    assert stored["coral"]["lagoon_depth"] == 9.0 and stored["subsidence"] == pytest.approx(0.45)
    assert stored["grid"]["resolution"] == [RES, RES]


def test_rebuilding_an_eroded_island_asks_first_and_forgets_the_erosion(sketch_object, monkeypatch):
    """An Erode replaced the island's terrain: with Re-apply Erosions off, the button asks before
    rebuilding it from the sketch (invoke shows a confirmation naming the erosion; declined,
    nothing changes); run directly, it rebuilds and the island no longer says it was eroded. With
    it on (the default) nothing is lost, so nothing is asked (test_17_erosion_stack.py)."""
    island = _run()
    activate(island)
    assert bpy.ops.atoll.erode(preset="rain", particles=200, iterations=2) == {"FINISHED"}
    assert erosion_build.EROSION_PROPERTY in island
    eroded = world_vertices(island)[:, 2].copy()
    activate(sketch_object)
    assert ops.eroded_island(bpy.context) == island
    assert "rain" in ops.erosion_summary(island)
    asked = []

    def decline(context, operator, event, title, message, confirm_text):
        asked.append(message)
        return {"CANCELLED"}

    # Background Blender runs operators without invoke: the button's invoke is called as Blender
    # would, on a stand-in that records whether it went on to execute.
    monkeypatch.setattr(ops, "confirm", decline)
    ran = []
    button = types.SimpleNamespace(
        _sync_from_scene=lambda context: None, execute=lambda context: ran.append(1) or {"FINISHED"}, reapply_erosions=True
    )
    assert ops.ATOLL_OT_island_from_sketch.invoke(button, bpy.context, None) == {"FINISHED"} and ran  # the stack keeps it
    ran.clear()
    button.reapply_erosions = False
    assert ops.ATOLL_OT_island_from_sketch.invoke(button, bpy.context, None) == {"CANCELLED"}
    assert len(asked) == 1 and island.name in asked[0] and "rain" in asked[0] and not ran
    np.testing.assert_array_equal(world_vertices(island)[:, 2], eroded)  # declined: nothing changed
    assert bpy.ops.atoll.island_from_sketch(resolution=RES, reapply_erosions=False) == {"FINISHED"}
    assert erosion_build.EROSION_PROPERTY not in island and erosion_build.REPORT_PROPERTY not in island
    assert ops.eroded_island(bpy.context) is None
    assert not np.array_equal(world_vertices(island)[:, 2], eroded)
    assert ops.ATOLL_OT_island_from_sketch.invoke(button, bpy.context, None) == {"FINISHED"} and ran  # nothing to ask


def test_the_lagoon_and_back_reef_depths_move_the_island(sketch_object, atoll):
    """The sidebar's Lagoon Depth and Back Reef Depth deepen the lagoon of the island in the
    scene (they moved it by 0.55 m and 0.6 m when coral could only build up)."""

    def band_depth(name, **kwargs):
        island = _run(resolution=128, **kwargs)
        regions = mesh_attribute(island.data, "region", np.int32)
        return -float(world_vertices(island)[:, 2][regions == atoll.REGIONS.index(name)].mean())

    assert band_depth("lagoon", lagoon_depth=15.0) - band_depth("lagoon", lagoon_depth=6.0) > 3.0
    assert band_depth("back_reef", back_reef_depth=8.0) - band_depth("back_reef", back_reef_depth=3.0) > 2.0
