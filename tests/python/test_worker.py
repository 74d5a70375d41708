"""The worker-process path gives the same island and erosion as in-process, and the same errors;
a running job (in a thread or a worker) cancels at once."""

import dataclasses
import json
import os
import time

import numpy as np
import pytest

import atoll
from atoll import worker


def test_worker_matches_in_process():
    scene = atoll.default_scene()
    scene["island"]["grid"]["resolution"] = [48, 48]
    here = atoll.generate_island(scene)
    there = worker.run_island(scene)
    for name in ("height", "regions", "coral", "xtilde"):
        assert np.array_equal(getattr(here, name), getattr(there, name))
    assert here.origin == there.origin and here.cell_size == there.cell_size


def test_worker_reports_bad_input_as_scene_error():
    scene = atoll.default_scene()
    scene["island"]["subsidence"] = -1
    with pytest.raises(atoll.SceneError, match="island.subsidence"):
        worker.run_island(scene)


def test_worker_failure_is_an_error_not_a_crash():
    with pytest.raises(RuntimeError, match="failed"):
        worker.run_island(atoll.default_scene(), python="/bin/false")


# --- erosion jobs: in a thread of this process or in a worker process (atoll.jobs) -----------------

RESULT_FIELDS = (
    "preset",
    "representation",
    "report",
    "scene",
    "height",
    "erosion",
    "deposition",
    "origin",
    "cell_size",
    "density",
    "voxel_erosion",
    "voxel_deposition",
    "voxel_material",
    "voxel_origin",
    "voxel_size",
    "mesh_vertices",
    "mesh_faces",
    "vertex_erosion",
    "vertex_deposition",
)


def slope(n=24):
    return np.linspace(0.0, 30.0, n * n, dtype=np.float32).reshape(n, n)


def erosion_inputs(particles=30, iterations=2, output=None, **section):
    scene = {"erosion": {"preset": "rain", "particles": particles, "iterations": iterations, **section}}
    return atoll.erosion_spec.ErosionInputs(scene=scene, height=slope(), origin=(0.0, 0.0), cell_size=(10.0, 10.0), output=output)


def sheet(n=20, size=40.0):
    """An open mesh facing up (counter-clockwise seen from above), gently tilted."""
    xs, ys = np.meshgrid(np.linspace(0.0, size, n), np.linspace(0.0, size, n))
    vertices = np.column_stack([xs.ravel(), ys.ravel(), 0.2 * xs.ravel()])
    k = np.arange(n * n).reshape(n, n)
    lower = np.stack([k[:-1, :-1].ravel(), k[:-1, 1:].ravel(), k[1:, 1:].ravel()], axis=1)
    upper = np.stack([k[:-1, :-1].ravel(), k[1:, 1:].ravel(), k[1:, :-1].ravel()], axis=1)
    return vertices, np.concatenate([lower, upper])


def assert_same_result(here, there):
    for name in RESULT_FIELDS:
        a, b = getattr(here, name), getattr(there, name)
        if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
            assert a.dtype == b.dtype and np.array_equal(a, b), name
        else:
            assert a == b and type(a) is type(b), name
    assert len(here.trajectories) == len(there.trajectories)
    for a, b in zip(here.trajectories, there.trajectories, strict=False):
        assert a.dtype == b.dtype and np.array_equal(a, b)


def test_the_worker_runs_an_erosion_like_in_process():
    inputs = erosion_inputs(record_trajectories=3)
    here = atoll.jobs.ErosionJob(inputs).run()
    there = atoll.jobs.ErosionJob(inputs, worker=True).run()
    assert here.result.representation == "height_field" and here.result.erosion.max() > 0.0
    assert len(here.result.trajectories) > 0
    assert_same_result(here.result, there.result)
    # ... and the same as atoll.erode itself
    direct = atoll.erode(inputs.scene, height=inputs.height, origin=inputs.origin, cell_size=inputs.cell_size)
    np.testing.assert_array_equal(direct.height, there.result.height)


def test_the_worker_runs_volumetric_and_mesh_erosions_and_writes_their_files(tmp_path):
    voxels = erosion_inputs(particles=40, iterations=1, preset="coastal", terrain={"cells": [16, 16, 8]})
    here = atoll.jobs.ErosionJob(dataclasses.replace(voxels, output=(str(tmp_path / "here"), "v"))).run()
    there = atoll.jobs.ErosionJob(dataclasses.replace(voxels, output=(str(tmp_path / "there"), "v")), worker=True).run()
    assert here.result.density is not None
    assert_same_result(here.result, there.result)
    assert os.path.isfile(there.paths["vdb"]) and there.paths["vdb"].startswith(str(tmp_path / "there"))
    assert {os.path.basename(p) for p in here.paths.values()} == {os.path.basename(p) for p in there.paths.values()}

    vertices, faces = sheet()
    mesh = atoll.erosion_spec.ErosionInputs(
        scene={
            "erosion": {
                "preset": "rain",
                "particles": 60,
                "iterations": 1,
                "particle": {"radius": 3.0},
                "terrain": {"representation": "mesh"},
                "water_level": -100.0,
            }
        },
        mesh_vertices=vertices,
        mesh_faces=faces,
    )
    here = atoll.jobs.ErosionJob(mesh).run()
    there = atoll.jobs.ErosionJob(mesh, worker=True).run()
    assert here.result.vertex_erosion is not None and here.result.vertex_erosion.max() > 0.0
    assert_same_result(here.result, there.result)


def test_the_worker_reports_bad_erosion_input_as_in_process():
    inputs = erosion_inputs(particle={"restitution": 5.0})
    with pytest.raises(atoll.SceneError) as here:
        atoll.jobs.ErosionJob(inputs).run()
    with pytest.raises(atoll.SceneError) as there:
        atoll.jobs.ErosionJob(inputs, worker=True).run()
    assert "erosion.particle.restitution" in str(here.value)
    assert str(there.value) == str(here.value)
    # the error crosses the process boundary as data: the same path and detail
    assert (
        (there.value.path, there.value.detail)
        == (here.value.path, here.value.detail)
        == ("erosion.particle.restitution", here.value.detail)
    )


@pytest.mark.parametrize("worker", [False, True], ids=["thread", "worker"])
def test_cancelling_a_running_job_returns_at_once(worker):
    job = atoll.jobs.ErosionJob(erosion_inputs(particles=10_000, iterations=100), worker=worker).start()
    time.sleep(0.5)  # well under way (the whole run takes minutes)
    done, _ = job.poll()
    assert not done and atoll.jobs.running_jobs() == [job]
    start = time.monotonic()
    job.cancel()
    elapsed = time.monotonic() - start
    assert elapsed < 0.2, f"cancel() took {elapsed:.3f} s"
    assert job.wait(30.0), "the cancelled run stops on its own"
    assert job.cancelled and job.poll() == (True, 1.0)
    with pytest.raises(atoll.Cancelled):
        job.result()
    assert atoll.jobs.running_jobs() == []


def ecosystem_inputs(**kw):
    from atoll.ecosystem import EcosystemInputs

    scene = {
        "ecosystem": {
            "terrain": {"initial": "cone", "cells": [48, 48], "cell_size": 4.0},
            "iterations": 3,
            "spawns_per_type": 2,
        }
    }
    height = np.fromfunction(lambda j, i: 10.0 - 0.3 * np.hypot(i - 24, j - 24) * 4.0, (48, 48)).astype(np.float32)
    mask = np.ones((48, 48))
    mask[:, :24] = 0.0
    return EcosystemInputs(scene=scene, height=height, origin=(-96.0, -96.0), cell_size=(4.0, 4.0), mask=mask, **kw)


def test_the_worker_runs_an_ecosystem_like_in_process():
    inputs = ecosystem_inputs()
    here = atoll.jobs.EcosystemJob(inputs).run().result
    there = atoll.jobs.EcosystemJob(inputs, worker=True).run().result
    assert here.objects, "something grows on the cone"
    for name in ("height", "base_height", "currents"):
        assert np.array_equal(getattr(here, name), getattr(there, name))
    assert here.materials.keys() == there.materials.keys()
    for name in here.materials:
        assert np.array_equal(here.materials[name], there.materials[name])
    assert [o["id"] for o in here.objects] == [o["id"] for o in there.objects]
    for a, b in zip(here.objects, there.objects, strict=True):
        assert np.array_equal(a["points"], b["points"]) and a["age"] == b["age"] and a["type"] == b["type"]
    assert (here.time, here.water_level) == (there.time, there.water_level)
    assert json.loads(json.dumps(here.reports)) == there.reports  # tuples cross as lists
    # the mask crossed the process boundary: without it other objects grow
    unmasked = atoll.jobs.EcosystemJob(dataclasses.replace(inputs, mask=None), worker=True).run().result
    assert [o["points"].tolist() for o in unmasked.objects] != [o["points"].tolist() for o in there.objects]


def test_the_worker_reports_bad_ecosystem_input_as_in_process():
    inputs = ecosystem_inputs()
    inputs.scene["ecosystem"]["iteration_time"] = -1
    with pytest.raises(atoll.SceneError) as here:
        atoll.jobs.EcosystemJob(inputs).run()
    with pytest.raises(atoll.SceneError) as there:
        atoll.jobs.EcosystemJob(inputs, worker=True).run()
    assert (there.value.path, there.value.detail) == (here.value.path, here.value.detail)
