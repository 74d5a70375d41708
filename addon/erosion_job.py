"""An erosion run as a job that another thread can watch and cancel; no bpy in here.

The Erode operator builds plain ``ErosionInputs`` from bpy data on the main thread,
then hands them to an ``ErosionJob``: ``start()`` runs ``atoll.erode`` in a Python
thread (the engine releases the GIL and polls the ``atoll.Job`` token), ``poll()``
tells whether it is done and how far it got, ``cancel()`` asks it to stop and waits,
``result()`` gives the ``atoll.ErosionResult`` (and the written files) or raises what
the engine raised (``atoll.SceneError``, ``atoll.Cancelled`` ...). ``run()`` does the
same synchronously in the calling thread: scripts, tests and redo use it.

Nothing here touches bpy: the worker thread must not, and this keeps the job logic
testable in the bpy module, which has no event loop for a modal operator.

Also here, as plain functions: the scene dict of a run (``erosion_scene``) from the
flat parameter values and the preset, and the mass-balance sentence.
"""

import copy
import math
import threading
from dataclasses import dataclass, field

import numpy as np

# Engine limits (atoll.LIMITS, from native/include/atoll/core/Limits.h), checked here too so that
# an absurd count is refused before a thread starts; a test keeps them equal to the engine's.
MAX_PARTICLES_PER_ITERATION = 1_000_000
MAX_ITERATIONS = 10_000
MAX_PARTICLES_PER_RUN = 10_000_000

# Operator/sidebar particle parameters -> keys of the preset's erosion.particle section.
PARTICLE_KEYS = (("particle_radius", "radius"), ("particle_density", "density"), ("restitution", "restitution"),
                 ("erosion_factor", "erosion"), ("deposition_factor", "deposition"), ("capacity", "capacity"))

class ErosionInputError(ValueError):
    """A problem with the inputs, found before the engine runs; the message says what to fix."""


@dataclass
class ErosionInputs:
    """Everything one ``atoll.erode`` call takes, as plain data (no Blender objects).

    ``output``: ``(folder, stem)`` to write the files of a volumetric result into (in the
    worker thread, after the run), or None.
    """

    scene: dict
    height: np.ndarray = None  # float32 (ny, nx) [m], or None for the preset's own terrain
    origin: tuple = None       # world (x0, y0) of sample [0, 0] [m]
    cell_size: tuple = None    # (dx, dy) [m]
    output: tuple = None
    write_height_outputs: bool = False  # also write the EXR/PLY of a height-based result
    mesh_vertices: np.ndarray = None  # float (n, 3) world [m]: the terrain of the "mesh" representation
    mesh_faces: np.ndarray = None     # int (m, 3) triangles

    def kwargs(self):
        out = {"height": self.height, "origin": self.origin, "cell_size": self.cell_size}
        if self.mesh_vertices is not None:
            out["mesh"] = (self.mesh_vertices, self.mesh_faces)
        return out


@dataclass
class ErosionOutcome:
    """What a finished job hands back: the engine's result and the files written for it."""

    result: object
    paths: dict = field(default_factory=dict)
    seconds: float = 0.0


def _tidy(value):
    """The shortest decimal that rounds to the same float32 (Blender stores floats in single
    precision): 0.3, not 0.30000001192092896."""
    return float(str(np.float32(value)))


def preset_values(preset):
    """Flat parameter values (the operator's names) of a preset dict (``atoll.erosion_preset``)."""
    erosion = preset.get("erosion", {})
    particle = erosion.get("particle", {})
    values = {"particles": int(erosion.get("particles", 100)), "iterations": int(erosion.get("iterations", 10))}
    for name, key in PARTICLE_KEYS:
        if key in particle:
            values[name] = float(particle[key])
    return values


def check_counts(particles, iterations):
    """Refuse particle counts that make no sense, with a message saying why."""
    if particles < 1:
        raise ErosionInputError(f"Particles per iteration is {particles}: at least 1 is needed for any erosion")
    if iterations < 1:
        raise ErosionInputError(f"Iterations is {iterations}: at least 1 is needed for any erosion")
    if particles > MAX_PARTICLES_PER_ITERATION:
        raise ErosionInputError(
            f"Particles per iteration is {particles:,}: at most {MAX_PARTICLES_PER_ITERATION:,}")
    if iterations > MAX_ITERATIONS:
        raise ErosionInputError(f"Iterations is {iterations:,}: at most {MAX_ITERATIONS:,}")
    if particles * iterations > MAX_PARTICLES_PER_RUN:
        raise ErosionInputError(
            f"{particles:,} particles × {iterations:,} iterations = {particles * iterations:,} particles: "
            f"at most {MAX_PARTICLES_PER_RUN:,} in one run")


def merge_patch(target, patch):
    """RFC 7386 merge of *patch* into a copy of *target* (null removes a key)."""
    if not isinstance(patch, dict):
        return copy.deepcopy(patch)
    out = copy.deepcopy(target) if isinstance(target, dict) else {}
    for key, value in patch.items():
        if value is None:
            out.pop(key, None)
        else:
            out[key] = merge_patch(out.get(key), value)
    return out


def erosion_scene(values, preset, water_level, flow=None, overrides=None):
    """The scene dict of a run: ``{"erosion": {"preset": name, ...overrides}}``.

    *values* are the flat parameters (particles, iterations, seed, particle_radius ...);
    *preset* the preset dict. Particle parameters equal (in float32) to the preset's are
    left out, so that the scene says only what the artist changed; counts, seed and
    water level are always written. *flow*: ``{"air": ..., "water": ...}`` overrides (a
    medium left out keeps the preset's flow), or None. *overrides*: extra keys of the
    erosion section (a dict, merged last).
    """
    ours = preset_values(preset)
    section = {"preset": preset["name"], "particles": int(values["particles"]),
               "iterations": int(values["iterations"]), "seed": int(values.get("seed", 0)),
               "water_level": _tidy(water_level)}
    particle = {}
    for name, key in PARTICLE_KEYS:
        if name not in values:
            continue
        value = _tidy(values[name])
        if name not in ours or _tidy(ours[name]) != value:
            particle[key] = value
    if particle:
        section["particle"] = particle
    if flow:
        section["flow"] = copy.deepcopy(flow)
    trajectories = int(values.get("trajectory_count", 0)) if values.get("show_trajectories") else 0
    if trajectories > 0:
        section["record_trajectories"] = trajectories
    if values.get("terrain") == 'MESH':  # the mesh itself, whatever the preset's representation
        section["terrain"] = {"representation": "mesh"}
    scene = {"erosion": section}
    if overrides:
        scene["erosion"] = merge_patch(section, overrides)
    return scene


def _volume(v):
    v = float(v)
    if not math.isfinite(v):
        return f"{v} m³"
    if abs(v) >= 1000.0:
        return f"{v:,.0f} m³"
    if abs(v) >= 10.0:
        return f"{v:.1f} m³"
    return f"{v:.3g} m³"


def balance_text(report):
    """'Eroded 12.3 m³, deposited 11.9 m³, 0.4 m³ still in suspension' (+ what left the terrain)."""
    text = (f"Eroded {_volume(report.get('detached', 0.0))}, deposited {_volume(report.get('deposited', 0.0))}, "
            f"{_volume(report.get('suspended', 0.0))} still in suspension")
    lost = float(report.get("lost", 0.0))
    if lost > 0.0:
        text += f", {_volume(lost)} carried off the terrain"
    return text


class ErosionJob:
    """One ``atoll.erode`` run on *inputs*, in a thread (``start``) or here (``run``)."""

    def __init__(self, inputs, atoll):
        self.inputs = inputs
        self._atoll = atoll
        self._job = atoll.Job()
        self._thread = None
        self._outcome = None
        self._error = None
        self._done = threading.Event()

    # -- the work, in whichever thread runs it (no bpy!) --
    def _work(self):
        import time
        start = time.perf_counter()
        try:
            result = self._atoll.erode(self.inputs.scene, job=self._job, **self.inputs.kwargs())
            paths = {}
            volumetric = getattr(result, "density", None) is not None
            if self.inputs.output is not None and (volumetric or self.inputs.write_height_outputs):
                folder, stem = self.inputs.output
                paths = dict(self._atoll.write_erosion_outputs(result, folder, stem))
            self._outcome = ErosionOutcome(result=result, paths=paths, seconds=time.perf_counter() - start)
        except BaseException as err:  # handed to result(), in the main thread
            self._error = err
        finally:
            self._done.set()

    # -- the controlling side --
    def start(self):
        """Run the engine in a daemon thread; returns at once."""
        if self._thread is not None or self._done.is_set():
            raise RuntimeError("this erosion job was already started")
        self._thread = threading.Thread(target=self._work, name="atoll-erosion", daemon=True)
        _RUNNING.add(self)
        self._thread.start()
        return self

    def run(self):
        """Run the engine in this thread and return ``result()``."""
        if self._thread is not None or self._done.is_set():
            raise RuntimeError("this erosion job was already started")
        self._work()
        return self.result()

    def poll(self):
        """``(done, progress)``: whether the run has ended (finished, failed or cancelled), 0..1."""
        done = self._done.is_set()
        if done:
            _RUNNING.discard(self)
        return done, (1.0 if done else float(min(max(self._job.progress, 0.0), 1.0)))

    @property
    def progress(self):
        return self.poll()[1]

    def wait(self, timeout=None):
        """Wait for the thread to end; True if it has."""
        if self._thread is not None:
            self._thread.join(timeout)
        return self._done.is_set()

    def cancel(self, timeout=30.0):
        """Ask the engine to stop and wait (up to *timeout* s) for the thread; True if it ended."""
        self._job.cancel()
        ended = self.wait(timeout)
        if ended:
            _RUNNING.discard(self)
        return ended

    @property
    def cancelled(self):
        return isinstance(self._error, self._atoll.Cancelled)

    def result(self):
        """The ``ErosionOutcome``; raises what the run raised. Only once the run has ended."""
        if not self._done.is_set():
            raise RuntimeError("the erosion job is still running")
        _RUNNING.discard(self)
        if self._error is not None:
            raise self._error
        return self._outcome


_RUNNING = set()


def running_jobs():
    """Jobs started and not yet seen finished."""
    return [job for job in list(_RUNNING) if not job._done.is_set()]


def cancel_all(timeout=5.0):
    """Cancel every running job (the add-on is being unregistered)."""
    for job in list(_RUNNING):
        job.cancel(timeout)
    _RUNNING.clear()
