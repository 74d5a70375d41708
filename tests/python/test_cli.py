"""The atoll command-line tool on the default scene and on a bad scene file."""

import json
import os
import struct
import subprocess

import numpy as np

import atoll

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CLI = os.path.join(os.environ.get("ATOLL_BUILD_DIR", os.path.join(ROOT, "build")), "bin", "atoll")


def test_default_scene_to_files(tmp_path):
    run = subprocess.run([CLI, "island", "-o", str(tmp_path), "-r", "64"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    for ext in ("exr", "png", "ply", "scene.json"):
        path = tmp_path / f"island.{ext}"
        assert path.exists() and str(path) in run.stdout
    written = json.loads((tmp_path / "island.scene.json").read_text())
    assert written["island"]["grid"]["resolution"] == [64, 64]


def test_cli_and_api_agree(tmp_path):
    scene = atoll.default_scene()
    scene["island"]["grid"]["resolution"] = [40, 40]
    atoll.save_scene(scene, tmp_path / "s.json")
    run = subprocess.run([CLI, "island", str(tmp_path / "s.json"), "-o", str(tmp_path)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    with open(tmp_path / "island.ply", "rb") as f:
        data = f.read()
    header, body = data.split(b"end_header\n", 1)
    assert b"element vertex 1600" in header
    island = atoll.generate_island(scene)
    # the PLY's first vertex z equals the API's height at sample (0, 0)
    x, y, z = struct.unpack("<fff", body[:12])
    assert z == island.height[0, 0] and x == np.float32(island.origin[0])


def test_bad_scene_file_names_the_problem(tmp_path):
    scene = atoll.default_scene()
    scene["island"]["coral"]["crest_depth"] = -3
    (tmp_path / "bad.json").write_text(json.dumps(scene))
    run = subprocess.run([CLI, "validate", str(tmp_path / "bad.json")], capture_output=True, text=True)
    assert run.returncode == 2
    assert "island.coral.crest_depth: must be in [0, 30]" in run.stderr


def test_erode_a_mesh_and_erode_its_ply_again(tmp_path):
    first = tmp_path / "first.json"
    first.write_text(
        json.dumps(
            {
                "erosion": {
                    "preset": "rain",
                    "particles": 40,
                    "iterations": 1,
                    "terrain": {"representation": "mesh", "cells": [32, 32]},
                }
            }
        )
    )
    out = subprocess.run([CLI, "-j", "1", "erode", str(first), "-o", str(tmp_path / "a")], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    ply = tmp_path / "a" / "rain.ply"
    header = ply.read_bytes()[:600]
    assert b"property float erosion" in header and b"property float deposition" in header
    second = tmp_path / "second.json"
    second.write_text(
        json.dumps(
            {
                "erosion": {
                    "preset": "rain",
                    "particles": 40,
                    "iterations": 1,
                    "terrain": {"representation": "mesh", "mesh": str(ply)},
                }
            }
        )
    )
    again = subprocess.run([CLI, "erode", str(second), "-o", str(tmp_path / "b")], capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    assert "on mesh" in again.stdout and "balance error" in again.stdout
    missing = second.read_text().replace(str(ply), str(tmp_path / "nowhere.ply"))
    second.write_text(missing)
    bad = subprocess.run([CLI, "erode", str(second), "-o", str(tmp_path / "c")], capture_output=True, text=True)
    assert bad.returncode != 0 and "nowhere.ply" in bad.stderr


def test_the_same_scene_gives_the_same_files_byte_for_byte(tmp_path):
    """Two runs write identical files, VDB headers included (their UUID comes from the content)."""
    scene = {
        "erosion": {"preset": "coastal", "particles": 30, "iterations": 1, "terrain": {"cells": [24, 24, 12], "cell_size": 10.0}}
    }
    (tmp_path / "s.json").write_text(json.dumps(scene))
    for out in ("a", "b"):
        subprocess.run([CLI, "erode", str(tmp_path / "s.json"), "-o", str(tmp_path / out)], check=True, capture_output=True)
    names = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert "coastal.vdb" in names
    for name in names:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    # A different terrain gives a different UUID (bytes 21..56 of the header).
    scene["erosion"]["terrain"]["cells"] = [28, 28, 12]
    (tmp_path / "s.json").write_text(json.dumps(scene))
    subprocess.run([CLI, "erode", str(tmp_path / "s.json"), "-o", str(tmp_path / "c")], check=True, capture_output=True)
    assert (tmp_path / "a" / "coastal.vdb").read_bytes()[21:57] != (tmp_path / "c" / "coastal.vdb").read_bytes()[21:57]


def test_run_runs_every_section_of_a_scene_in_order(tmp_path):
    scene = json.loads(subprocess.run([CLI, "scene", "--default"], check=True, capture_output=True, text=True).stdout)
    scene["island"]["grid"]["resolution"] = [48, 48]
    scene["erosion"] = {"preset": "rain", "terrain": {"initial": "island"}, "particles": 100, "iterations": 1}
    (tmp_path / "s.json").write_text(json.dumps(scene))
    run = subprocess.run([CLI, "run", str(tmp_path / "s.json"), "-o", str(tmp_path / "out")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "ran 2 sections" in run.stdout
    names = {p.name for p in (tmp_path / "out").iterdir()}
    assert {"scene.exr", "scene.png", "scene.ply", "scene.scene.json", "scene.eroded.exr", "scene.eroded.ply"} <= names
    scene["eroison"] = {}
    (tmp_path / "bad.json").write_text(json.dumps(scene))
    run = subprocess.run([CLI, "run", str(tmp_path / "bad.json"), "-o", str(tmp_path / "bad")], capture_output=True, text=True)
    assert run.returncode == 2 and "eroison: unknown section" in run.stderr and not (tmp_path / "bad").exists()


def test_run_erodes_an_island_on_the_cell_size_its_erosion_section_asks_for(tmp_path):
    # The erosion section's own terrain.cell_size resamples the island's heights (the preset's
    # cells and cell_size are for its own terrain): a coarser grid runs and the written section says so.
    scene = json.loads(subprocess.run([CLI, "scene", "--default"], check=True, capture_output=True, text=True).stdout)
    scene["island"]["grid"]["resolution"] = [48, 48]
    scene["erosion"] = {"preset": "rain", "terrain": {"initial": "island", "cell_size": 200.0}, "particles": 20, "iterations": 1}
    (tmp_path / "s.json").write_text(json.dumps(scene))
    run = subprocess.run([CLI, "run", str(tmp_path / "s.json"), "-o", str(tmp_path / "out")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    written = json.loads(next((tmp_path / "out").glob("*eroded*.json")).read_text())
    assert written["terrain"]["cell_size"] == 200.0
    nx, ny = written["terrain"]["cells"]
    assert 2 <= nx < 48 and 2 <= ny < 48
