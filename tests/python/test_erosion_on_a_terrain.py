"""Presets on an artist's terrain: scaled to its extent, voxel overrides on given heights, the net
change, the balance line, and the inside-out guard (plain Python; the engine only where it runs)."""

import numpy as np
import pytest
from meshes import icosphere as _icosphere

import atoll
from atoll import erosion_mesh, erosion_scale, erosion_spec

# ---- scaling a preset to a terrain ----------------------------------------------------------


def test_the_preset_s_own_terrain_is_scale_one():
    preset = atoll.erosion_preset("rain")
    scaled = erosion_scale.scale_preset(preset, (0.0, 0.0, 0.0), (2000.0, 2000.0, 500.0))
    assert scaled.scale == pytest.approx(1.0)
    assert scaled.section["particle"]["radius"] == pytest.approx(20.0)


@pytest.mark.parametrize("radius", [1.0, 50.0])
def test_lengths_follow_the_terrain_s_extent(radius):
    vertices, _ = _icosphere(radius)
    low, high = erosion_scale.terrain_bounds(vertices)
    for name in ("rain", "river", "karst", "volcano"):
        preset = atoll.erosion_preset(name)
        scaled = erosion_scale.scale_preset(preset, low, high)
        ratio = 2.0 * radius / max(erosion_scale.preset_extent(preset)[:2])
        assert scaled.scale == pytest.approx(ratio)
        assert scaled.section["particle"]["radius"] == pytest.approx(preset["erosion"]["particle"]["radius"] * ratio)
        assert erosion_scale.radius_warnings(scaled.radius, low, high) == [], name
        if "radius_max" in preset["erosion"]["particle"]:
            assert scaled.section["particle"]["radius_max"] == pytest.approx(preset["erosion"]["particle"]["radius_max"] * ratio)
        if "jitter" in preset["emitter"]:
            assert scaled.section["emitter"]["jitter"] == pytest.approx(preset["emitter"]["jitter"] * ratio)


@pytest.mark.parametrize("name", ["karst", "tunnel", "meanders", "river", "volcano"])
def test_point_sources_keep_their_place_in_the_terrain(name):
    """A source at a fraction of the preset's terrain lands at that fraction of the target's bounds."""
    preset = atoll.erosion_preset(name)
    low, high = (-300.0, 1000.0, -40.0), (500.0, 1400.0, 60.0)
    scaled = erosion_scale.scale_preset(preset, low, high)
    ex, ey, ez = erosion_scale.preset_extent(preset)
    source, mapped = preset["emitter"]["position"], scaled.section["emitter"]["position"]
    assert mapped[0] == pytest.approx(low[0] + source[0] / ex * (high[0] - low[0]))
    assert mapped[1] == pytest.approx(low[1] + source[1] / ey * (high[1] - low[1]))
    for k in (0, 1):
        assert low[k] <= mapped[k] <= high[k]
    if ez is not None:
        assert mapped[2] == pytest.approx(low[2] + source[2] / ez * (high[2] - low[2]))


def test_water_levels_keep_their_side_of_the_terrain():
    low, high = (0.0, 0.0, 10.0), (4.0, 4.0, 12.0)
    karst = erosion_scale.scale_preset(atoll.erosion_preset("karst"), low, high)
    river = erosion_scale.scale_preset(atoll.erosion_preset("river"), low, high)
    coastal = erosion_scale.scale_preset(atoll.erosion_preset("coastal"), low, high)
    assert karst.water_level > high[2]  # flooded, as the preset's block
    assert river.water_level < low[2]  # dry
    assert low[2] < coastal.water_level < high[2]  # a third of the way up the cliff
    assert coastal.water_level == pytest.approx(10.0 + 2.0 * 100.0 / 300.0)


def test_voxel_size_is_scaled_on_a_grid_terrain_only():
    low, high = (0.0, 0.0, 0.0), (5000.0, 5000.0, 300.0)
    coastal = erosion_scale.scale_preset(atoll.erosion_preset("coastal"), low, high, grid_terrain=True)
    assert coastal.section["terrain"]["cell_size"] == pytest.approx(50.0)  # 10 m x 5
    assert coastal.section["terrain"]["cells"] == [101, 101]
    assert "terrain" not in erosion_scale.scale_preset(atoll.erosion_preset("coastal"), low, high).section
    assert "terrain" not in erosion_scale.scale_preset(atoll.erosion_preset("rain"), low, high, grid_terrain=True).section


def test_meander_wavelength_and_stroke_widths_scale():
    low, high = (0.0, 0.0, 0.0), (6.4, 6.4, 1.6)
    meanders = erosion_scale.scale_preset(atoll.erosion_preset("meanders"), low, high)
    assert meanders.section["flow"]["water"]["wavenumber"] == pytest.approx(10.0)  # 1/m, wavelength ÷ 10
    strokes = {"kind": "strokes", "strokes": [{"points": [[0, 0, 0], [2000, 0, 0]], "width": 100.0}]}
    preset = {**atoll.erosion_preset("rain"), "flow": {"air": strokes, "water": {"kind": "none"}}}
    air = erosion_scale.scale_preset(preset, low, (20.0, 20.0, 5.0)).section["flow"]["air"]
    assert air["strokes"][0]["width"] == pytest.approx(1.0)
    assert air["strokes"][0]["points"][1][0] == pytest.approx(20.0)


@pytest.mark.parametrize("name", ["karst", "tunnel", "meanders"])
def test_the_voxel_presets_erode_an_island_once_scaled(name):
    # Presets with sources at fixed places and, for the karst, a critical shear that only fast
    # impacts on a 10 m particle exceed: scaled onto the default island they erode it (karst,
    # tunnel and meanders detached 0 m^3 on an island).
    island = atoll.generate_island(atoll.default_scene())
    height, cell = island.height[::8, ::8].copy(), (island.cell_size[0] * 8, island.cell_size[1] * 8)
    ny, nx = height.shape
    low = (island.origin[0], island.origin[1], float(height.min()))
    high = (low[0] + (nx - 1) * cell[0], low[1] + (ny - 1) * cell[1], float(height.max()))
    preset = atoll.erosion_preset(name)
    scaled = erosion_scale.scale_preset(preset, low, high, grid_terrain=True)
    if name == "karst":
        tau = preset["erosion"]["particle"]["critical_shear"]
        assert scaled.section["particle"]["critical_shear"] == pytest.approx(tau * scaled.scale**-0.5)
    section = {"preset": name, **scaled.section, "water_level": scaled.water_level}
    r = atoll.erode({"erosion": section}, height=height, origin=island.origin, cell_size=cell)
    assert r.report["detached"] > 0.0


def test_a_large_radius_is_warned_about_and_a_huge_one_refused():
    low, high = (0.0, 0.0, 0.0), (10.0, 20.0, 5.0)
    assert erosion_scale.radius_warnings(0.5, low, high) == []
    assert "20 %" in erosion_scale.radius_warnings(2.0, low, high)[0]
    with pytest.raises(erosion_spec.ErosionSpecError, match="radius 20 m"):
        erosion_scale.radius_warnings(20.0, low, high)  # the default preset's on a 10 m rock


def test_a_run_that_detached_nothing_is_warned_about():
    assert erosion_scale.run_warnings({"detached": 0.0, "contacts": 0})[0].startswith("The run eroded nothing")
    assert erosion_scale.run_warnings({"detached": 1.5}) == []


def test_the_scene_takes_the_scaled_preset_under_what_the_artist_changed():
    preset = atoll.erosion_preset("river")
    scaled = erosion_scale.scale_preset(preset, (0.0, 0.0, 0.0), (5.0, 5.0, 1.0))
    values = erosion_spec.preset_values(preset)
    scene = erosion_spec.erosion_scene(values, preset, 0.0, scaled=scaled.section)["erosion"]
    assert scene["particle"]["radius"] == pytest.approx(0.075)
    assert scene["emitter"]["position"][0] == pytest.approx(0.4)
    changed = erosion_spec.erosion_scene({**values, "particle_radius": 0.3}, preset, 0.0, scaled=scaled.section)["erosion"]
    assert changed["particle"]["radius"] == pytest.approx(0.3)  # the artist's value, as given
    other = erosion_spec.erosion_scene(values, preset, 0.0, overrides={"emitter": {"kind": "rain"}}, scaled=scaled.section)
    assert other["erosion"]["emitter"] == {"kind": "rain"}  # another kind replaces the scaled source
    atoll.resolve_erosion(other)
    atoll.resolve_erosion({"erosion": scene})  # the engine reads the scaled section


# ---- the engine on a scaled preset ----------------------------------------------------------


@pytest.mark.parametrize("radius", [1.0, 50.0])
def test_the_default_preset_on_an_icosphere_leaves_it_whole(radius):
    vertices, faces = _icosphere(radius, 3)
    low, high = erosion_scale.terrain_bounds(vertices)
    preset = atoll.erosion_preset("rain")
    scaled = erosion_scale.scale_preset(preset, low, high)
    scene = erosion_spec.erosion_scene(
        {**erosion_spec.preset_values(preset), "terrain": "MESH"}, preset, scaled.water_level, scaled=scaled.section
    )
    result = atoll.erode(scene, mesh=(vertices, faces))
    moved = np.linalg.norm(np.asarray(result.mesh_vertices, dtype=np.float64) - vertices, axis=1)
    assert moved.max() < 0.05 * radius
    before, after = erosion_mesh.check_not_inside_out(vertices, faces, result.mesh_vertices)
    assert after > 0.9 * before


# ---- voxel overrides on given heights -------------------------------------------------------


def _hill(n=40, cell=5.0):
    x = np.arange(n) * cell
    gx, gy = np.meshgrid(x, x)
    centre = 0.5 * (n - 1) * cell
    return (30.0 * np.exp(-((gx - centre) ** 2 + (gy - centre) ** 2) / (2 * (0.25 * n * cell) ** 2))).astype(np.float32)


@pytest.mark.parametrize(
    "terrain, voxel",
    [({}, 5.0), ({"cell_size": 2.5}, 2.5), ({"cell_size": 13.0}, 13.0), ({"cells": [14, 14]}, 15.0)],
)
def test_cells_and_cell_size_set_the_voxels_of_given_heights(terrain, voxel):
    height = _hill()
    section = {"preset": "coastal", "particles": 10, "iterations": 1, "water_level": 10.0}
    if terrain:
        section["terrain"] = terrain
    result = atoll.erode({"erosion": section}, height=height, origin=(100.0, -50.0), cell_size=(5.0, 5.0))
    assert result.voxel_size == pytest.approx(voxel)
    assert result.voxel_origin[0] == pytest.approx(100.0) and result.voxel_origin[1] == pytest.approx(-50.0)
    nz, ny, nx = result.density.shape
    assert (nx - 1) * voxel <= 39 * 5.0 + 1e-6 and (nx - 1) * voxel > 39 * 5.0 - voxel


def test_resampling_keeps_the_heights():
    height = _hill()
    fine, cell = atoll.mesh_grid.resample_grid(height, (0.0, 0.0), (5.0, 5.0), 2.5)
    assert cell == (2.5, 2.5) and fine.shape == (79, 79)
    np.testing.assert_allclose(fine[::2, ::2], height, atol=1e-5)
    assert fine.max() <= height.max() + 1e-5


def test_height_fields_take_a_cell_size_too():
    height = _hill()
    result = atoll.erode(
        {"erosion": {"preset": "rain", "particles": 10, "iterations": 1, "terrain": {"cell_size": 10.0}}},
        height=height,
        origin=(0.0, 0.0),
        cell_size=(5.0, 5.0),
    )
    assert tuple(result.cell_size) == pytest.approx((10.0, 10.0))
    assert result.height.shape == (20, 20)


# ---- the net change, the balance line, inside out -------------------------------------------


def test_the_net_change_is_deposition_minus_erosion_and_the_height_s_change():
    height = _hill()
    result = atoll.erode({"erosion": {"preset": "rain", "particles": 300, "iterations": 2}}, height=height, cell_size=(5.0, 5.0))
    grid = atoll.mesh_grid.HeightGrid(height, (0.0, 0.0), (5.0, 5.0), "GRID")
    surface = erosion_mesh.eroded_surface(result, grid, source_vertex_count=height.size)
    net = surface.attributes[erosion_mesh.NET_CHANGE_ATTRIBUTE]
    np.testing.assert_array_equal(net, surface.attributes["deposition"] - surface.attributes["erosion"])
    assert net.min() < 0.0 < net.max()
    # measured independently: the height field's own change (this representation conserves matter)
    np.testing.assert_allclose(net, (result.height - height).ravel(), atol=1e-3)


def test_the_balance_line_names_what_was_not_applied_and_emitted():
    report = {"detached": 12.34, "deposited": 11.9, "suspended": 0.44, "lost": 0.0}
    assert erosion_spec.balance_text(report) == "Eroded 12.3 m³, deposited 11.9 m³, 0.44 m³ still in suspension"
    with_both = erosion_spec.balance_text({**report, "not_applied": 0.25, "emitted": 3.0})
    assert with_both.endswith(", 0.25 m³ not applied, 3 m³ carried in at emission")
    without_emitted = erosion_spec.balance_text({**report, "not_applied": -1.0})
    assert without_emitted.endswith(", -1 m³ not applied")
    assert "carried in" in erosion_spec.balance_text({**report, "emitted": 0.0})


def test_an_inside_out_result_is_refused():
    vertices, faces = _icosphere(2.0)
    volume = erosion_mesh.enclosed_volume(vertices, faces)
    assert volume == pytest.approx(4.0 / 3.0 * np.pi * 8.0, rel=0.05)
    assert erosion_mesh.enclosed_volume(vertices + 100.0, faces) == pytest.approx(volume)
    with pytest.raises(erosion_mesh.InsideOutError, match="inside out"):
        erosion_mesh.check_not_inside_out(vertices, faces, -vertices)  # every vertex through the centre
    crushed = vertices.copy()
    crushed[:, 2] *= -0.01  # flattened through itself
    with pytest.raises(erosion_mesh.InsideOutError):
        erosion_mesh.check_not_inside_out(vertices, faces, crushed)
    assert erosion_mesh.check_not_inside_out(vertices, faces, vertices * 0.9)[1] > 0.0
    # an open sheet facing up: the matter under it
    sheet_v = np.array([[0, 0, 1.0], [1, 0, 1.0], [1, 1, 1.0], [0, 1, 1.0]])
    sheet_f = np.array([[0, 1, 2], [0, 2, 3]])
    assert erosion_mesh.enclosed_volume(sheet_v, sheet_f, base=0.0) == pytest.approx(1.0)
