"""`atoll ecosystem` and `atoll run` on scenes with an ecosystem section: the files written, the
objects at plausible places, a bad scene refused naming the field with nothing written."""

import copy
import json
import math
import os
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CLI = os.path.join(os.environ.get("ATOLL_BUILD_DIR", os.path.join(ROOT, "build")), "bin", "atoll")

pytestmark = pytest.mark.skipif(not os.access(CLI, os.X_OK), reason=f"the CLI is not built ({CLI})")

OUTPUTS = ("objects.json", "ecosystem.exr", "currents.exr", "ecosystem.png", "ecosystem.json")

# A coral living at 10 m of depth, on a cone of 10 m rising from a floor at -30 m over a 50 m
# radius: depth 10 m (height -10 m) lies at r = 50 (10 + 10) / 40 = 25 m.
DEFINITIONS = {
    "schema": "atoll.ecosystem-definitions",
    "version": 1,
    "materials": {"sand": {"diffusion": 0.5, "decay": 0.1}},
    "types": {
        "coral": {"skeleton": "point", "fitness": "gauss(depth, 10, 3)", "target_radius": 2.0, "color": [1, 0.3, 0.3]},
    },
}
CELL = 2.0


def cone_scene():
    return {
        "ecosystem": {
            "definitions": copy.deepcopy(DEFINITIONS),
            "terrain": {"initial": "cone", "cells": [61, 61], "cell_size": CELL, "height": 10, "floor": -30, "radius": 50},
            "iterations": 2,
            "spawns_per_type": 4,
            "currents": {"simulate": False},
        }
    }


def run(*args, cwd=None):
    return subprocess.run([CLI, "-j", "2", *args], capture_output=True, text=True, timeout=300, cwd=cwd)


def test_ecosystem_on_a_cone_writes_its_files_and_places_corals_at_their_depth(tmp_path):
    scene = tmp_path / "cone.json"
    scene.write_text(json.dumps(cone_scene()))
    out = run("ecosystem", str(scene), "-o", str(tmp_path / "out"), "--stem", "cone")
    assert out.returncode == 0, out.stderr
    for suffix in OUTPUTS:
        path = tmp_path / "out" / f"cone.{suffix}"
        assert path.exists() and str(path) in out.stdout, suffix
    doc = json.loads((tmp_path / "out" / "cone.objects.json").read_text())
    corals = [o for o in doc["objects"] if o["type"] == "coral"]
    assert corals, doc
    for o in corals:
        assert o["skeleton"] == "point" and len(o["points"]) == 1 and o["forced"] is False
        x, y = o["points"][0]
        assert abs(math.hypot(x, y) - 25.0) <= 2 * CELL, o
        assert o["fitness"] > 0.5
    assert [r["alive"] for r in doc["iterations"]][-1] == len(doc["objects"])
    resolved = json.loads((tmp_path / "out" / "cone.ecosystem.json").read_text())
    assert resolved["terrain"]["radius"] == 50 and resolved["water_level"] == 0
    assert set(resolved["definitions"]["types"]) == {"coral"}


def test_a_bad_scene_exits_2_naming_the_field_and_writes_nothing(tmp_path):
    scene = cone_scene()
    scene["ecosystem"]["events"] = [{"kind": "water_level", "amount": -1}, {"kind": "subsidence", "sigma": -3}]
    (tmp_path / "bad.json").write_text(json.dumps(scene))
    out = run("ecosystem", str(tmp_path / "bad.json"), "-o", str(tmp_path / "out"))
    assert out.returncode == 2
    assert "ecosystem.events[1].sigma" in out.stderr
    assert not (tmp_path / "out").exists()
    scene = cone_scene()
    scene["ecosystem"]["definitions"]["types"]["coral"]["fitness"] = "gauss(depth, 10"
    (tmp_path / "bad.json").write_text(json.dumps(scene))
    out = run("validate", str(tmp_path / "bad.json"))
    assert out.returncode == 2 and "ecosystem.definitions.types.coral.fitness: column" in out.stderr


def test_validate_reports_the_section(tmp_path):
    (tmp_path / "cone.json").write_text(json.dumps(cone_scene()))
    out = run("validate", str(tmp_path / "cone.json"))
    assert out.returncode == 0, out.stderr
    assert "ecosystem (1 object types, 1 materials, cone terrain 61x61, 2 iterations)" in out.stdout


def test_run_grows_the_ecosystem_on_the_island(tmp_path):
    island = json.loads(run("scene", "--default").stdout)
    island["island"]["grid"]["resolution"] = [48, 48]
    scene = {
        "island": island["island"],
        "ecosystem": {
            "definitions": "default",
            "terrain": {"initial": "island"},
            "iterations": 1,
            "currents": {"simulate": False},
            "transport": {"max_steps": 2000},
        },
    }
    (tmp_path / "s.json").write_text(json.dumps(scene))
    out = run("run", str(tmp_path / "s.json"), "-o", str(tmp_path / "out"))
    assert out.returncode == 0, out.stderr
    for suffix in ("exr", "png", "ply", "scene.json", *OUTPUTS):
        assert (tmp_path / "out" / f"scene.{suffix}").exists(), suffix
    doc = json.loads((tmp_path / "out" / "scene.objects.json").read_text())
    resolved = json.loads((tmp_path / "out" / "scene.ecosystem.json").read_text())
    assert resolved["terrain"] == {"initial": "island"}
    types = set(resolved["definitions"]["types"])
    assert all(o["type"] in types for o in doc["objects"])


def test_the_default_scene_runs_without_the_source_tree(tmp_path):
    out = run("ecosystem", "-o", str(tmp_path / "out"), cwd=str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert "built-in default scene" in out.stdout
    for suffix in OUTPUTS:
        assert (tmp_path / "out" / f"scene.{suffix}").exists(), suffix
