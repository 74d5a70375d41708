"""Particle erosion through the Python API: the mass balance on every representation,
determinism, errors, and the qualitative result the thesis describes for each preset (§5.6)."""

import json
import os
import pickle
import subprocess

import numpy as np
import pytest
from meshes import icosphere, mesh_volume

import atoll

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CLI = os.environ.get("ATOLL_CLI", os.path.join(os.environ.get("ATOLL_BUILD_DIR", os.path.join(ROOT, "build")), "bin", "atoll"))


def run(preset, **overrides):
    return atoll.erode({"erosion": {"preset": preset, **overrides}})


def balanced(report):
    """The report's own identities: particles carry only what the terrain gave (plus what they
    were emitted with), and the terrain changed by what was laid minus what was taken."""
    scale = max(report["detached"], report["deposited"], 1e-9)
    particle = report["detached"] + report["emitted"] - report["deposited"] - report["suspended"] - report["lost"]
    terrain = (report["volume_after"] - report["volume_before"]) - (report["deposited"] - report["detached"])
    return abs(particle) <= 1e-9 * scale, abs(terrain) <= 1e-6 * scale + 1e-9 * report["volume_before"]


def measured_matter(result):
    """The terrain's matter [m^3] from the returned arrays, not from the report: heights times
    the cell area, densities times the voxel volume, or the divergence theorem on the mesh."""
    if result.mesh_based:
        return mesh_volume(result.mesh_vertices, result.mesh_faces)
    if result.height is not None:
        cx, cy = result.cell_size
        return float(result.height.astype(np.float64).sum() * cx * cy)
    return float(result.density.astype(np.float64).sum() * result.voxel_size**3)


CONSERVING = [
    ("height_field", "rain", {"terrain": {"cells": [40, 40], "cell_size": 20.0}}),
    ("layered", "rain", {"terrain": {"representation": "layered", "cells": [40, 40], "cell_size": 20.0}}),
    ("density_voxels", "tunnel", {}),
    ("density_voxels", "wind", {}),
    ("density_voxels", "volcano", {"particles": 150, "iterations": 3, "terrain": {"cells": [40, 40, 20], "cell_size": 125.0}}),
    ("binary_voxels", "rain", {"terrain": {"representation": "binary_voxels", "cells": [40, 40, 20], "cell_size": 20.0}}),
    ("mesh", "rain", {"particle": {"radius": 6.0}, "water_level": -1000.0, "terrain": {"representation": "mesh"}}),
]


@pytest.mark.parametrize(("representation", "preset", "overrides"), CONSERVING, ids=[f"{r}-{p}" for r, p, _ in CONSERVING])
def test_matter_measured_from_the_returned_terrain_is_conserved(representation, preset, overrides):
    # The change of the terrain's matter, measured on the arrays the run returns against the same
    # run without particles, is what the particles laid minus what they took: no matter is made
    # or lost, within 1e-6 of the volume detached (the thesis' conserving presets, §5.5).
    mesh = icosphere(100.0) if representation == "mesh" else None
    control = atoll.erode({"erosion": {"preset": preset, **overrides, "particles": 0}}, mesh=mesh)
    r = atoll.erode({"erosion": {"preset": preset, **overrides}}, mesh=mesh)
    assert r.representation == representation
    report = r.report
    assert report["detached"] > 0 and report["contacts"] > 0
    measured = measured_matter(r) - measured_matter(control)
    assert measured == pytest.approx(report["deposited"] - report["detached"], abs=1e-6 * report["detached"]), report
    particle_ok, terrain_ok = balanced(report)
    assert particle_ok and terrain_ok and report["balanced"], report
    assert len(r.mesh_vertices) > 0 and r.mesh_faces.max() < len(r.mesh_vertices)


def test_the_volcano_s_initial_load_is_booked_as_emitted():
    r = run("volcano", particles=150, iterations=3, terrain={"cells": [40, 40, 20], "cell_size": 125.0})
    report = r.report
    assert report["emitted"] > 0
    # Without the emitted load the particles' books would not close.
    missing = report["detached"] - report["deposited"] - report["suspended"] - report["lost"]
    assert missing == pytest.approx(-report["emitted"], rel=1e-9)


def test_implicit_terrains_report_the_change_of_their_surface():
    # Metaballs: the report follows the zero set (sampled per ball), so the density sampled on the
    # returned grid changes by deposited - detached within a few per cent of the detached volume.
    control = run("meanders", particles=0)
    r = run("meanders")
    report = r.report
    measured = measured_matter(r) - measured_matter(control)
    assert report["detached"] > 100.0
    assert measured == pytest.approx(report["deposited"] - report["detached"], abs=0.05 * report["detached"])
    assert balanced(report)[0]


def test_same_result_whatever_the_thread_count():
    scene = {"erosion": {"preset": "rain", "particles": 300, "iterations": 3, "terrain": {"cells": [48, 48], "cell_size": 20.0}}}
    one = atoll.erode(scene, threads=1)
    two = atoll.erode(scene, threads=2)
    assert np.array_equal(one.height, two.height)
    assert one.report == two.report


def test_given_height_field_is_eroded():
    island = atoll.generate_island(atoll.default_scene())
    small = island.height[::8, ::8].copy()
    cell = (island.cell_size[0] * 8, island.cell_size[1] * 8)
    r = atoll.erode(
        {"erosion": {"preset": "rain", "particles": 200, "iterations": 2, "water_level": 0.0}},
        height=small,
        origin=island.origin,
        cell_size=cell,
    )
    assert r.height.shape == small.shape
    assert not np.array_equal(r.height, small)
    assert r.origin == pytest.approx(island.origin)


def test_rain_carves_slopes_and_fills_valleys():
    r = run("rain", particles=400, iterations=4, terrain={"cells": [64, 64], "cell_size": 20.0})
    before = (r.height + r.erosion - r.deposition)[1:-1, 1:-1]
    h = r.height + r.erosion - r.deposition
    concavity = h[1:-1, :-2] + h[1:-1, 2:] + h[:-2, 1:-1] + h[2:, 1:-1] - 4 * h[1:-1, 1:-1]  # > 0 in valleys
    eroded = (r.erosion > r.deposition + 1e-3)[1:-1, 1:-1]
    filled = (r.deposition > r.erosion + 1e-3)[1:-1, 1:-1]
    assert eroded.sum() > 100 and filled.sum() > 100
    assert before[eroded].mean() > before[filled].mean() + 10.0  # matter goes downhill
    assert concavity[filled].mean() > 0 > concavity[eroded].mean()  # deposits in valleys, erosion on ridges and sides


def test_landslide_is_smoother_than_rain():
    def roughness(h):
        lap = h[1:-1, :-2] + h[1:-1, 2:] + h[:-2, 1:-1] + h[2:, 1:-1] - 4 * h[1:-1, 1:-1]
        return np.abs(lap).mean()

    terrain = {"cells": [64, 64], "cell_size": 20.0}
    rain = run("rain", particles=400, iterations=4, terrain=terrain)
    slide = run("landslide", particles=400, iterations=4, terrain=terrain)
    change = lambda r: r.erosion + r.deposition  # noqa: E731
    assert roughness(slide.height) < roughness(rain.height)
    assert change(slide).max() < change(rain).max()


def test_coastal_erosion_undercuts_the_cliff_at_the_water_line():
    r = run("coastal", particles=80, iterations=3, terrain={"cells": [40, 30, 30], "cell_size": 10.0})
    d = r.density  # (nz, ny, nx)
    water_k = int(round((r.scene["erosion"]["water_level"] - r.voxel_origin[2]) / r.voxel_size))
    removed = r.voxel_erosion.sum(axis=(1, 2))
    band = removed[max(0, water_k - 3) : water_k + 3].sum()
    assert band > 0.5 * removed.sum()  # the bite is at the water line
    overhangs = 0
    for k in range(max(1, water_k - 3), min(d.shape[0] - 1, water_k + 3)):
        overhangs += np.count_nonzero((d[k] < 0.5) & (d[k + 2 :].max(axis=0) > 0.5))
    assert overhangs > 0, "matter above an emptied voxel at the water line: an overhang"
    assert not r.report["conserves_matter"]


def test_volcano_gains_mass():
    r = run("volcano", particles=150, iterations=4, terrain={"cells": [40, 40, 20], "cell_size": 125.0})
    assert r.report["deposited"] > r.report["detached"]
    assert r.report["volume_after"] > r.report["volume_before"]


def test_karst_follows_the_softest_layer():
    r = run("karst", particles=300, iterations=6, terrain={"cells": [40, 40, 25], "cell_size": 4.0})
    nz = r.density.shape[0]
    z = r.voxel_origin[2] + r.voxel_size * np.arange(nz)
    top = 0.9 * nz * r.voxel_size
    soft = (z > 0.5 * nz * r.voxel_size) & (z < 0.6 * nz * r.voxel_size)
    hard = (z < top) & ~soft
    before = atoll.erode(
        {"erosion": {"preset": "karst", "particles": 0, "iterations": 0, "terrain": {"cells": [40, 40, 25], "cell_size": 4.0}}}
    ).density
    lost = (before > 0.5) & (r.density < 0.5)
    per_layer = lost.sum(axis=(1, 2))
    assert per_layer[soft].mean() > 3 * per_layer[hard].mean()
    # Corrosion: the dissolved matter leaves with the water instead of settling again.
    assert r.report["volume_after"] < r.report["volume_before"]
    assert r.report["suspended"] > 10 * r.report["deposited"]


def test_meanders_follow_the_sinusoidal_field():
    r = run("meanders", particles=20, iterations=1, record_trajectories=20)
    dy, sx = [], []
    for path in r.trajectories:
        for a, b in zip(path[:-1], path[1:], strict=False):
            if b[2] > 5.5 and a[2] > 5.5:  # in the air: carried by the field
                dy.append(b[1] - a[1])
                sx.append(np.sin(a[0]))
    assert len(dy) > 50
    assert np.corrcoef(dy, sx)[0, 1] > 0.9


def test_wind_carries_air_borne_particles_downwind():
    windy = run("wind", particles=100, iterations=1, record_trajectories=100)
    still = run("wind", particles=100, iterations=1, record_trajectories=100, flow={"air": {"kind": "none"}})
    drift = lambda r: np.mean([p[-1][0] - p[0][0] for p in r.trajectories])  # noqa: E731
    assert windy.report["detached"] > 0
    assert drift(windy) > 1.0 > abs(drift(still))  # the terrain-warped wind blows towards +x


def test_wind_sand_blasts_the_windward_side_of_the_rock_columns():
    # Goblins (§5.6.6): the wind blows towards +x; the columns' faces that look upwind lose more.
    r = run("wind")
    nz, ny, nx = r.density.shape
    vs, o = r.voxel_size, r.voxel_origin
    x = o[0] + vs * np.arange(nx)
    y = o[1] + vs * np.arange(ny)
    z = o[2] + vs * np.arange(nz)
    rock = (z > 0.1 * nz * vs + vs) & (z < 0.6 * nz * vs)  # above the sand floor, below the tops
    worn = r.voxel_erosion[rock].sum(axis=0)
    windward = leeward = 0.0
    for cx, cy in ((0.3, 0.3), (0.7, 0.35), (0.35, 0.7), (0.65, 0.65)):  # the columns of "columns"
        dx, dy = x[None, :] - cx * nx * vs, y[:, None] - cy * ny * vs
        near = np.hypot(dx, dy) < 0.07 * nx * vs + 2 * vs
        windward += worn[near & (dx < -0.5 * np.abs(dy))].sum()
        leeward += worn[near & (dx > 0.5 * np.abs(dy))].sum()
    assert windward > 0.5  # voxels' worth of rock worn away
    assert windward > 5 * leeward


def test_underwater_currents_scour_the_seabed():
    r = run("underwater", particles=200, iterations=3, terrain={"cells": [48, 48], "cell_size": 20.0})
    assert r.report["contacts"] > 0 and r.report["detached"] > 0
    level = r.scene["erosion"]["water_level"]
    assert (r.height < level).all()  # all of it under water


def _tunnel_profile(result):
    """Net voxels dug out per 1 m slab along the crack of the "tunnel" block (within 6 voxels of
    it, the crack as native/src/erosion/InitialTerrains.cpp makes it), and the volumes removed and
    laid there [m^3]."""
    net = (result.voxel_erosion - result.voxel_deposition).astype(np.float64)  # (nz, ny, nx), > 0 dug
    nz, ny, nx = net.shape
    vs = result.voxel_size
    z = result.voxel_origin[2] + vs * (np.arange(nz) + 0.5)
    y = result.voxel_origin[1] + vs * (np.arange(ny) + 0.5)
    x = result.voxel_origin[0] + vs * (np.arange(nx) + 0.5)
    crack_z = 0.7 * nz * vs - 0.6 * nz * vs * x / (nx * vs)
    near = (np.abs(z[:, None, None] - crack_z[None, None, :]) < 6 * vs) & (np.abs(y - 0.5 * ny * vs) < 6 * vs)[None, :, None]
    dug = np.where(near, net, 0.0).sum(axis=(0, 1))
    removed = np.where(near, np.clip(net, 0, None), 0.0).sum() * vs**3
    laid = np.where(near, np.clip(-net, 0, None), 0.0).sum() * vs**3
    return dug, removed, laid


def test_tunnel_is_dug_along_the_crack():
    # Table 5.1 "Tunnel": run-off entering the crack digs a tunnel along it, more removed than laid.
    # (It used to creep and stop: the first 5 of 100 slabs changed, the rest of the crack did not.)
    dug, removed, laid = _tunnel_profile(run("tunnel"))
    assert np.mean(dug > 1.0) > 0.6  # more than a voxel dug out of most 1 m slabs of the crack
    assert removed > 2 * laid


def _river_channel(result, control):
    cut = (control.height - result.height).astype(np.float64)  # (ny, nx), > 0 where eroded
    cell = result.cell_size[0]
    reach = np.where(cut.max(axis=0) > max(0.5, 0.1 * cut.max()))[0]  # slabs across the slope
    length = (reach.max() - reach.min() + 1) * cell if len(reach) else 0.0
    width = np.median([(cut[:, i] > 0.5 * cut[:, i].max()).sum() * cell for i in reach]) if len(reach) else 0.0
    return cut, length, width


def test_river_erodes_a_narrow_channel_along_its_slope():
    # Table 5.1 "River" against the same slope without particles: a channel from the source along
    # most of the 500 m slope, narrow for its length, no mound. (It used to dig an 85 m pit beside
    # the source and pile a 142 m mound below it; 11 % of the slope was eroded.)
    control, r = run("river", particles=0), run("river")
    cut, length, width = _river_channel(r, control)
    slope = cut.shape[1] * r.cell_size[0]
    assert length > 0.6 * slope
    assert width < 0.15 * length
    assert -cut.min() < 0.5 * cut.max()  # what is laid down stays far below what is dug
    source = r.scene["emitter"]["position"]
    rows = np.abs(r.origin[1] + r.cell_size[1] * np.arange(cut.shape[0]) - source[1]) < 3 * width
    assert cut[rows].clip(0).sum() > 0.8 * cut.clip(0).sum()  # along the source's line, not spread


@pytest.mark.parametrize(("preset", "dt", "tolerance"), [("rain", 0.05, 0.05), ("river", 0.05, 0.05), ("landslide", 0.025, 0.1)])
def test_totals_converge_as_the_time_step_shrinks(preset, dt, tolerance):
    # The same run with dt and dt/2 detaches the same volume within a few per cent: detachment
    # lasts as long as a contact does, not one step (it used to halve with the step: 1.61e7 ->
    # 8.07e6 m^3). The landslide's slow, hopping particles converge more slowly (+11 % from 0.05 s
    # to 0.025 s, +6 % from there to 0.0125 s).
    extra = {"iterations": 10} if preset == "river" else {}
    totals = [run(preset, time_step=step, **extra).report["detached"] for step in (dt, dt / 2)]
    assert totals[1] == pytest.approx(totals[0], rel=tolerance)


def test_a_drop_on_a_plain_comes_to_rest_and_lays_its_load_there():
    # The rest test leaves out the settling speed (which always pushes into the ground): a drop
    # stops well before its lifetime, with few contacts, and its load settles.
    r = run(
        "rain",
        particles=1,
        iterations=1,
        emitter={"kind": "source", "position": [500.0, 500.0, 0.0], "above_ground": 5.0, "velocity": [2.0, 0.0, 0.0]},
        particle={"restitution": 0.5},
        terrain={"cells": [50, 50], "cell_size": 20.0, "initial": "plain"},
    )
    report = r.report
    # (It used to bounce until max_bounces, 200 contacts: |v + w_s| never fell below rest_speed.)
    assert 0 < report["contacts"] < 120 and report["steps"] < 200
    assert abs(report["suspended"]) < 1e-6 * report["detached"] and report["lost"] == 0.0  # (float rounding)
    assert report["deposited"] == pytest.approx(report["detached"], rel=1e-6)


def test_errors_name_the_field():
    with pytest.raises(atoll.SceneError, match="erosion.preset: 'hail' is not a preset"):
        run("hail")
    with pytest.raises(atoll.SceneError, match="erosion.particle.radius"):
        run("rain", particle={"radius": -2})
    with pytest.raises(atoll.SceneError, match="erosion.particles"):
        run("rain", particles=10**9)
    with pytest.raises(atoll.SceneError, match="erosion.terrain.representation"):
        run("rain", terrain={"representation": "point_cloud"})
    with pytest.raises(atoll.SceneError, match="erosion.colour"):
        atoll.erode({"erosion": {"colour": 3}})
    with pytest.raises(atoll.SceneError, match="height"):
        atoll.erode({"erosion": {"preset": "rain"}}, height=np.full((8, 8), np.nan, np.float32))
    with pytest.raises(atoll.SceneError, match="must be"):
        atoll.erode({"erosion": {"preset": "rain", "particle": {"density": float("nan")}}})


def test_presets_are_data():
    assert set(atoll.EROSION_PRESETS) >= {
        "rain",
        "coastal",
        "meanders",
        "river",
        "landslide",
        "volcano",
        "karst",
        "tunnel",
        "wind",
        "underwater",
        "multi",
    }
    rain = atoll.erosion_preset("rain")
    assert rain["terrain"]["representation"] == "height_field"
    assert rain["erosion"]["particles"] == 100 and rain["erosion"]["iterations"] == 10  # Table 5.1
    resolved = atoll.resolve_erosion({"erosion": {"preset": "rain", "particles": 7}})
    assert resolved["erosion"]["particles"] == 7 and resolved["erosion"]["iterations"] == 10


def test_outputs(tmp_path):
    hf = run("rain", particles=50, iterations=1, terrain={"cells": [32, 32]})
    paths = atoll.write_erosion_outputs(hf, tmp_path, "rain")
    assert open(paths["exr"], "rb").read(4) == b"\x76\x2f\x31\x01"
    vox = run("coastal", particles=20, iterations=1, terrain={"cells": [24, 24, 12], "cell_size": 10.0})
    paths = atoll.write_erosion_outputs(vox, tmp_path, "coast")
    names = {g["name"] for g in atoll.vdb_summary(paths["vdb"])}
    assert {"density", "erosion", "deposition"} <= names
    # Terrains of several materials export them: the karst's limestone (4), its soft layer (0.25),
    # and the reference material (1) of whatever settles in the water above the block.
    karst = run("karst", particles=20, iterations=1, terrain={"cells": [24, 24, 12], "cell_size": 8.0})
    assert set(np.unique(karst.voxel_material)) == {0.25, 1.0, 4.0}
    paths = atoll.write_erosion_outputs(karst, tmp_path, "karst")
    grids = {g["name"]: g for g in atoll.vdb_summary(paths["vdb"])}
    assert {"density", "material"} <= set(grids)
    assert b"element face" in open(paths["ply"], "rb").read(400)


def test_cancel():
    job = atoll.Job()
    job.cancel()
    with pytest.raises(atoll.Cancelled):
        atoll.erode({"erosion": {"preset": "rain"}}, job=job)


def test_flow_refreshed_every_k_iterations_follows_the_changing_terrain():
    base = {"preset": "underwater", "particles": 150, "iterations": 4, "terrain": {"cells": [40, 40], "cell_size": 20.0}}
    static = atoll.erode({"erosion": base})
    refreshed = atoll.erode(
        {
            "erosion": base
            | {
                "flow": {
                    "water": {
                        "kind": "stable_fluids",
                        "inflow": [1.5, 0.0, 0.0],
                        "cells": [24, 24, 8],
                        "steps": 20,
                        "refresh_every": 2,
                    }
                }
            }
        }
    )
    assert static.report["flow_refreshes"] == 0
    assert refreshed.report["flow_refreshes"] == 1  # before iteration 2
    assert refreshed.report["balanced"] and static.report["balanced"]
    with pytest.raises(atoll.SceneError, match="erosion.flow.water.refresh_every"):
        atoll.erode({"erosion": base | {"flow": {"water": {"kind": "none", "refresh_every": -1}}}})


def _box(nx=24, size=20.0, height=8.0):
    """A closed box mesh (the solid under a flat 24 x 24 grid) as (vertices, faces)."""
    r = atoll.erode(
        {
            "erosion": {
                "preset": "rain",
                "particles": 0,
                "iterations": 0,
                "terrain": {"representation": "mesh", "cells": [nx, nx], "cell_size": size / (nx - 1), "initial": "plain"},
            }
        }
    )
    return r.mesh_vertices.copy(), r.mesh_faces.copy()


def test_any_closed_mesh_erodes_in_place_keeping_its_topology(tmp_path):
    vertices, faces = _box()
    lift = vertices.copy()
    lift[:, 2] += 100.0  # anywhere in space
    r = atoll.erode(
        {
            "erosion": {
                "preset": "rain",
                "particles": 80,
                "iterations": 2,
                "water_level": -1000.0,
                "particle": {"radius": 1.5},
                "terrain": {"representation": "mesh"},
            }
        },
        mesh=(lift, faces),
    )
    assert r.representation == "mesh" and r.mesh_based
    assert r.mesh_vertices.shape == lift.shape and np.array_equal(r.mesh_faces, faces)
    assert r.report["contacts"] > 0 and r.report["detached"] > 0 and r.report["balanced"]
    moved = np.linalg.norm(r.mesh_vertices - lift, axis=1)
    assert moved.max() > 0 and (moved <= r.vertex_erosion + r.vertex_deposition + 1e-3).all()
    assert moved.max() < 8.0  # small drops on a 20 m x 20 m x 17 m box: pits, no runaway vertex
    # Rain falls on the top and runs down the walls: the floor (lowest vertices, away from the
    # walls' reach) does not move.
    lo, hi = lift[:, :2].min(axis=0) + 2.0, lift[:, :2].max(axis=0) - 2.0
    floor = (lift[:, 2] < lift[:, 2].min() + 1e-3) & (lift[:, :2] > lo).all(axis=1) & (lift[:, :2] < hi).all(axis=1)
    assert floor.sum() > 100 and moved[floor].max() == 0.0
    paths = atoll.write_erosion_outputs(r, tmp_path, "box")
    assert set(paths) == {"ply", "json"}
    header = open(paths["ply"], "rb").read(600)
    assert b"property float erosion" in header and b"property float deposition" in header


def test_bad_meshes_are_named():
    vertices, faces = _box()
    with pytest.raises(ValueError, match="inside out"):
        atoll.erode({"erosion": {"preset": "rain", "terrain": {"representation": "mesh"}}}, mesh=(vertices, faces[:, ::-1]))
    with pytest.raises(ValueError, match="not a vertex"):
        atoll.erode(
            {"erosion": {"preset": "rain", "terrain": {"representation": "mesh"}}}, mesh=(vertices, faces + len(vertices))
        )
    bad = vertices.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        atoll.erode({"erosion": {"preset": "rain", "terrain": {"representation": "mesh"}}}, mesh=(bad, faces))


def test_python_writes_the_files_the_cli_writes(tmp_path):
    """One writer: the same scene through atoll.erode + write_erosion_outputs and through
    `atoll erode` gives the same bytes, file by file."""
    scene = {
        "erosion": {"preset": "coastal", "particles": 20, "iterations": 1, "terrain": {"cells": [24, 24, 12], "cell_size": 10.0}}
    }
    (tmp_path / "scene.json").write_text(json.dumps(scene))
    py_paths = atoll.write_erosion_outputs(atoll.erode(scene), tmp_path / "py", "coastal")
    subprocess.run([CLI, "erode", str(tmp_path / "scene.json"), "-o", str(tmp_path / "cli")], check=True, capture_output=True)
    assert set(py_paths) == {"vdb", "ply", "json"}
    for kind, path in py_paths.items():
        other = tmp_path / "cli" / os.path.basename(path)
        assert open(path, "rb").read() == other.read_bytes(), kind


def test_the_result_is_the_engine_s_own_type_its_arrays_views_and_it_pickles():
    r = run("rain", particles=50, iterations=1, terrain={"cells": [32, 32]})
    assert type(r) is atoll.ErosionResult
    assert np.shares_memory(r.height, r.height)  # a view of the result, not a fresh copy each time
    assert r.height.base is not None and r.mesh_faces.dtype == np.int32
    again = pickle.loads(pickle.dumps(r))
    for name in ("height", "erosion", "deposition", "mesh_vertices", "mesh_faces"):
        np.testing.assert_array_equal(getattr(again, name), getattr(r, name))
    assert again.report == r.report and again.scene == r.scene and again.origin == r.origin
    rebuilt = atoll.ErosionResult(
        preset=r.preset,
        representation=r.representation,
        report=r.report,
        scene=r.scene,
        height=r.height,
        erosion=r.erosion,
        deposition=r.deposition,
        origin=r.origin,
        cell_size=r.cell_size,
        mesh_vertices=r.mesh_vertices,
        mesh_faces=r.mesh_faces,
    )
    np.testing.assert_array_equal(rebuilt.height, r.height)
    with pytest.raises(ValueError, match="hieght"):
        atoll.ErosionResult(hieght=r.height)


def test_headroom_sets_how_high_particles_fly():
    # The rain starts just above the ground, and never above the top of the terrain's bounds: the
    # highest ground plus the headroom.
    terrain = {"cells": [40, 40], "cell_size": 20.0}
    top = run("rain", particles=0, terrain=terrain).height.max()
    start = {}
    for headroom in (5.0, 300.0):
        r = run("rain", particles=10, iterations=1, record_trajectories=10, terrain={**terrain, "headroom": headroom})
        start[headroom] = max(p[0][2] for p in r.trajectories)
    assert start[5.0] <= top + 5.0 + 1e-3 < start[300.0]
    with pytest.raises(atoll.SceneError, match="erosion.terrain.headroom: only height_field and layered"):
        run("tunnel", terrain={"headroom": 5.0})
