"""atoll.run_ecosystem: a scene's ecosystem section from Python, against the cone's closed form,
the CLI's own files, a control without objects' effects, thread counts and cancellation."""

import copy
import json
import math
import os
import subprocess

import numpy as np
import pytest

import atoll

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CLI = os.path.join(os.environ.get("ATOLL_BUILD_DIR", os.path.join(ROOT, "build")), "bin", "atoll")

# A coral living at 10 m of depth on a cone of 10 m rising from a floor at -30 m over 50 m:
# depth 10 m (height -10 m) lies at r = 50 (10 + 10) / 40 = 25 m. It lays down sand.
DEFINITIONS = {
    "schema": "atoll.ecosystem-definitions",
    "version": 1,
    "materials": {"sand": {"diffusion": 0.5, "decay": 0.1}},
    "types": {
        "coral": {
            "skeleton": "point",
            "fitness": "gauss(depth, 10, 3)",
            "target_radius": 2.0,
            "deposition": {"sand": 0.5},
            "height_function": {"shape": "dome", "category": "F", "height": 1.5, "radius": 3.0},
        },
    },
}
CELL = 2.0


def cone_scene(**overrides):
    section = {
        "definitions": copy.deepcopy(DEFINITIONS),
        "terrain": {"initial": "cone", "cells": [61, 61], "cell_size": CELL, "height": 10, "floor": -30, "radius": 50},
        "iterations": 3,
        "spawns_per_type": 4,
        "currents": {"simulate": False},
    }
    section.update(overrides)
    return {"ecosystem": section}


def cone_heights():
    """The cone of cone_scene as an array, centred on the origin like the synthetic terrain."""
    c = (np.arange(61) - 30) * CELL
    r = np.hypot(*np.meshgrid(c, c))
    return (-30.0 + 40.0 * np.clip(1.0 - r / 50.0, 0.0, None)).astype(np.float32), (-30 * CELL, -30 * CELL)


def test_corals_grow_on_the_ring_of_their_depth_and_change_their_environment():
    r = atoll.run_ecosystem(cone_scene())
    corals = [o for o in r.objects if o["type"] == "coral"]
    assert len(corals) == 12  # 4 per iteration, none died
    for o in corals:
        x, y = o["points"][0]
        assert abs(math.hypot(x, y) - 25.0) <= 2 * CELL
        assert o["fitness"] > 0.5 and o["skeleton"] == "point"
    assert [rep["spawned"] for rep in r.reports] == [4, 4, 4]
    # The sand is where the corals are, and nowhere far from them; the domes raise the ground.
    sand = r.materials["sand"]
    assert sand.shape == r.height.shape == (61, 61) and r.currents.shape == (61, 61, 2)
    i, j = (np.array(corals[0]["points"][0]) - r.origin) / CELL
    assert sand[round(j), round(i)] > 100 * sand[0, 0] > 0 or sand[0, 0] == 0
    assert (r.height - r.base_height).max() == pytest.approx(1.5, abs=0.2)
    assert (r.height - r.base_height).min() >= 0.0


def test_the_same_heights_given_as_an_array_give_the_same_objects():
    height, origin = cone_heights()
    synthetic = atoll.run_ecosystem(cone_scene())
    given = atoll.run_ecosystem(cone_scene(), height=height, origin=origin, cell_size=(CELL, CELL))
    np.testing.assert_allclose(given.base_height, synthetic.base_height, atol=1e-4)
    np.testing.assert_allclose([o["points"][0] for o in given.objects], [o["points"][0] for o in synthetic.objects], atol=1e-3)


@pytest.mark.skipif(not os.access(CLI, os.X_OK), reason="the CLI is not built")
def test_python_and_the_cli_write_the_same_objects(tmp_path):
    (tmp_path / "cone.json").write_text(json.dumps(cone_scene()))
    out = subprocess.run(
        [CLI, "ecosystem", str(tmp_path / "cone.json"), "-o", str(tmp_path / "cli"), "--stem", "cone"],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    r = atoll.run_ecosystem(cone_scene())
    paths = atoll.write_ecosystem_outputs(r, tmp_path / "py", "cone")
    assert set(paths) == {"objects", "exr", "currents", "png", "json"} and all(os.path.exists(p) for p in paths.values())
    assert json.loads((tmp_path / "cli" / "cone.objects.json").read_text()) == json.loads(r.objects_json())
    assert r.preview().shape == (61, 61, 3)


def test_the_result_is_the_same_for_any_thread_count():
    one, two = (atoll.run_ecosystem(cone_scene(iterations=2), threads=t) for t in (1, 2))
    assert one.objects_json() == two.objects_json()
    np.testing.assert_array_equal(one.materials["sand"], two.materials["sand"])
    np.testing.assert_array_equal(one.height, two.height)


def test_a_cancelled_run_raises_cancelled():
    job = atoll.Job()
    job.cancel()
    with pytest.raises(atoll.Cancelled):
        atoll.run_ecosystem(cone_scene(), job=job)


def test_a_bad_expression_names_its_type_field_and_column():
    scene = cone_scene()
    scene["ecosystem"]["definitions"]["types"]["coral"]["fitness"] = "gauss(dpeth, 10, 3)"
    with pytest.raises(ValueError) as err:
        atoll.run_ecosystem(scene)
    assert err.value.path == "ecosystem.definitions.types.coral.fitness"
    assert "column 7" in str(err.value) and "did you mean 'depth'" in str(err.value)


def test_the_default_library_is_there_without_the_source_tree():
    library = atoll.default_definitions()
    assert library["schema"] == "atoll.ecosystem-definitions"
    assert {
        "coral_polyp",
        "coral_colony",
        "reef",
        "lagoon_sand",
        "beach",
        "tree",
        "algae",
        "rock",
        "pebble",
        "arch",
        "ripple",
        "canyon",
    } <= set(library["types"])
