"""Outputs are atomic and validated first: a failed save or write leaves the folder as it was."""

import os
import threading

import numpy as np
import pytest

import atoll


def small_scene(resolution=32):
    scene = atoll.default_scene()
    scene["island"]["grid"]["resolution"] = resolution
    return scene


def listing(folder):
    return {
        name: open(os.path.join(folder, name), "rb").read() if os.path.isfile(os.path.join(folder, name)) else None
        for name in sorted(os.listdir(folder))
    }


def test_save_scene_refuses_a_bad_scene_and_keeps_the_file(tmp_path):
    path = tmp_path / "s.json"
    atoll.save_scene(small_scene(), path)
    before = listing(tmp_path)
    bad = small_scene()
    bad["island"]["subsidence"] = 5
    with pytest.raises(ValueError, match=r"^island\.subsidence: "):
        atoll.save_scene(bad, path)
    with pytest.raises(ValueError, match=r"^island\.grid\.center\[0\]: .*1e\+308"):
        atoll.save_scene({**bad, "island": {**small_scene()["island"], "grid": {"center": [1e308, 0]}}}, path)
    assert listing(tmp_path) == before


def test_a_target_that_is_a_folder_leaves_nothing_behind(tmp_path):
    island = atoll.generate_island(small_scene())
    (tmp_path / "island.ply").mkdir()
    (tmp_path / "keep.txt").write_text("artist's file")
    before = listing(tmp_path)
    with pytest.raises(OSError, match="island.ply"):
        atoll.write_outputs(island, tmp_path)
    assert listing(tmp_path) == before

    result = atoll.erode({"erosion": {"preset": "rain", "particles": 5, "iterations": 1, "terrain": {"cells": [16, 16]}}})
    (tmp_path / "rain.ply").mkdir()
    before = listing(tmp_path)
    with pytest.raises(OSError, match="rain.ply"):
        atoll.write_erosion_outputs(result, tmp_path, "rain")
    assert listing(tmp_path) == before


def test_a_failed_write_removes_the_folder_it_created(tmp_path):
    result = atoll.erode({"erosion": {"preset": "rain", "particles": 5, "iterations": 1, "terrain": {"cells": [16, 16]}}})
    result.mesh_faces[0, 0] = 10**9  # the PLY writer refuses a face index that is no vertex
    with pytest.raises(ValueError):
        atoll.write_erosion_outputs(result, tmp_path / "new" / "folder")
    assert not (tmp_path / "new").exists()


def test_concurrent_calls_with_their_own_thread_counts_give_the_same_terrain():
    scene = {"erosion": {"preset": "rain", "particles": 200, "iterations": 3, "terrain": {"cells": [48, 48]}}}
    reference = atoll.erode(scene, threads=2).height
    results = {}

    def run(name, threads):
        results[name] = atoll.erode(scene, threads=threads).height

    workers = [threading.Thread(target=run, args=(f"t{k}", 1 + k % 2)) for k in range(4)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    for height in results.values():
        np.testing.assert_array_equal(height, reference)
