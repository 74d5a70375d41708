"""Ecosystem and erosion alternating on one terrain (presets/ecosystem/scenes/scoured_reef.json,
docs/ecosystem.md "Coupled with erosion"): the materials make the ground's hardness, the currents
drive the erosion's water, the deposited sediment becomes sand. Each test measures the effect from
the returned grids against a control run without the link."""

import copy
import json
import os
import subprocess

import numpy as np
import pytest

import atoll

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCENE = os.path.join(ROOT, "presets", "ecosystem", "scenes", "scoured_reef.json")


def scene(rounds=2, still_water=True, reverse_current=False, **coupling):
    """The shipped scene, with its erosion's own water still (the ecosystem's currents are then the
    only water flow), nothing spawning (the forced reef alone makes materials), and the coupling's
    keys overridden."""
    with open(SCENE) as f:
        s = json.load(f)
    if still_water:
        s["erosion"]["flow"] = {"water": {"kind": "none"}}
    s["ecosystem"]["spawns_per_type"] = 0
    s["ecosystem"]["erosion"].update(rounds=rounds, **coupling)
    if reverse_current:
        stroke = s["ecosystem"]["currents"]["strokes"][0]
        stroke["points"] = stroke["points"][::-1]
    return s


@pytest.fixture(scope="module")
def coupled():
    return atoll.run_ecosystem(scene())


@pytest.fixture(scope="module")
def first_round():
    """The same scene stopped before the erosion pass: the environment the pass eroded."""
    return atoll.run_ecosystem(scene(rounds=1))


def terrain_before(result, k=0):
    p = result.erosion_passes[k]
    return result.base_height + p["erosion"] - p["deposition"]


def test_the_pass_erodes_with_the_hardness_of_the_materials_in_closed_form(coupled, first_round):
    # hardness = prod_m h_m ^ (M_m / (M_m + M_half)), from the materials as they were at the pass.
    definitions = atoll.default_definitions()["materials"]
    half = 1.0
    log_h = np.zeros(first_round.height.shape)
    for name, field in first_round.materials.items():
        amount = np.maximum(field, 0.0)
        log_h += np.log(definitions[name].get("hardness", 1.0)) * amount / (amount + half)
    [p] = coupled.erosion_passes
    assert p["after_iteration"] == 2
    np.testing.assert_allclose(p["hardness"], np.exp(log_h), rtol=1e-5)
    assert p["hardness"].max() > 1.3  # the reef's coral rock (hardness 3) covers its footprint


def test_a_reef_resists_erosion(coupled, first_round):
    control = atoll.run_ecosystem(scene(hardness=False))
    assert control.erosion_passes[0]["hardness"].size == 0
    footprint = first_round.materials["coral_rock"] > 0.25
    assert 100 < footprint.sum() < footprint.size / 4
    eroded, eroded_control = coupled.erosion_passes[0]["erosion"], control.erosion_passes[0]["erosion"]
    inside = eroded[footprint].sum() / eroded_control[footprint].sum()
    outside = eroded[~footprint].sum() / eroded_control[~footprint].sum()
    assert inside < 0.9, f"under the reef the hard ground lost {inside:.2f} of the control's matter"
    assert 0.95 < outside < 1.05, f"away from it {outside:.2f}"


@pytest.mark.parametrize("reverse", [False, True])
def test_the_currents_drive_the_erosion_into_the_slopes_facing_them(reverse):
    result = atoll.run_ecosystem(scene(reverse_current=reverse))
    still = atoll.run_ecosystem(scene(reverse_current=reverse, currents=False))
    # Without the currents the erosion's water is still: its neutral particles barely move (only
    # those emitted above the shoal's dry top fall and detach a little).
    p = result.erosion_passes[0]
    assert p["detached"] > 1e5
    assert still.erosion_passes[0]["detached"] < 1e-4 * p["detached"]
    # The slopes that face the current (rising downstream) are scoured (thesis §5.6.7).
    slope_x = np.gradient(terrain_before(result), result.cell_size[0], axis=1)
    facing = float((p["erosion"] * slope_x).sum() / p["erosion"].sum())
    along = np.sign(result.currents[..., 0].mean())
    assert along == (-1.0 if reverse else 1.0)
    assert facing * along > 0.2, f"eroded slopes' mean dH/dx {facing:.3f} against a current along {along:+.0f} x"


def test_the_deposited_sediment_becomes_sand(coupled):
    control = atoll.run_ecosystem(scene(sediment=None))
    p = coupled.erosion_passes[0]
    # The erosion before the first round ran in still water: nothing moved, so the sediment is the
    # pass's deposit less what it took back.
    sediment = np.maximum(0.0, p["deposition"] - p["erosion"])
    sand, sand_control = coupled.materials["sand"], control.materials["sand"]
    assert sand.sum() > 1000.0 * sand_control.sum()
    assert sand[sediment > 0.5].mean() > 5.0 * sand[sediment <= 0.01].mean()
    assert np.corrcoef(sand.ravel(), sediment.ravel())[0, 1] > 0.3


def test_the_rounds_alternate_and_report_each_pass():
    result = atoll.run_ecosystem(scene(rounds=3))
    assert [p["after_iteration"] for p in result.erosion_passes] == [2, 4]
    assert len(result.reports) == 6
    objects = json.loads(result.objects_json())
    assert [p["after_iteration"] for p in objects["erosion_passes"]] == [2, 4]
    section = json.loads(result.section_json)
    assert section["erosion"]["rounds"] == 3
    # The written section runs again to the same result.
    again = atoll.run_ecosystem({"erosion": scene(rounds=3)["erosion"], "ecosystem": section, "seed": 11})
    np.testing.assert_array_equal(again.base_height, result.base_height)


def test_the_same_scene_gives_the_same_grids_whatever_the_thread_count(coupled):
    one = atoll.run_ecosystem(scene(), threads=1)
    np.testing.assert_array_equal(one.base_height, coupled.base_height)
    np.testing.assert_array_equal(one.materials["sand"], coupled.materials["sand"])


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda s: s["ecosystem"]["erosion"].update(rounds=0), "ecosystem.erosion.rounds"),
        (lambda s: s["ecosystem"]["erosion"].update(cover=-1), "ecosystem.erosion.cover"),
        (lambda s: s["ecosystem"]["erosion"].update(sediment={"material": "mud"}), "ecosystem.erosion.sediment.material"),
        (lambda s: s["ecosystem"]["erosion"].update(speed=2), "ecosystem.erosion"),
        (lambda s: s["ecosystem"].update(terrain={"initial": "cone"}), "ecosystem.erosion"),
        (lambda s: s.pop("erosion"), "ecosystem.terrain.initial"),
        (lambda s: s["erosion"].update(terrain={"representation": "density_voxels"}), "ecosystem.terrain.initial"),
    ],
)
def test_bad_coupling_names_the_field(change, field):
    s = copy.deepcopy(scene())
    change(s)
    with pytest.raises(atoll.SceneError) as err:
        atoll.run_ecosystem(s)
    assert field in str(err.value)


CLI = os.path.join(os.environ.get("ATOLL_BUILD_DIR", os.path.join(ROOT, "build")), "bin", "atoll")


@pytest.mark.skipif(not os.access(CLI, os.X_OK), reason=f"the CLI is not built ({CLI})")
def test_the_cli_runs_the_shipped_coupled_scene(tmp_path):
    checked = subprocess.run([CLI, "validate", SCENE], capture_output=True, text=True, check=True).stdout
    assert "2 rounds of 2 iterations, an erosion pass between two" in checked
    subprocess.run([CLI, "ecosystem", SCENE, "-o", str(tmp_path)], capture_output=True, text=True, check=True)
    with open(tmp_path / "scene.objects.json") as f:
        written = json.load(f)
    [p] = written["erosion_passes"]
    assert p["after_iteration"] == 2 and p["detached"] > 0.0 and p["deposited"] > 0.0
    assert any(o["type"] == "reef" and o["forced"] for o in written["objects"])
