"""Engine runs as jobs that another thread can watch and cancel: an island, an erosion or an
ecosystem, in a thread of this process or in a worker process (``python -m atoll.worker``), behind
one interface.

    job = atoll.jobs.ErosionJob(inputs, worker=False).start()  # returns at once
    job.poll()      # (done, progress in 0..1)
    job.cancel()    # asks the run to stop; returns at once
    job.result()    # a JobOutcome, or raises what the run raised (SceneError, Cancelled ...)
    job.run()       # start and wait, in the calling thread: the same outcome

In a thread the engine releases the GIL and polls an ``atoll.Job`` token. In a worker the run
happens in a child Python process, so that not even a native failure can take the caller (an
artist's Blender session) down; the inputs and the result cross as .npz files, progress and
cancellation through the child's stdout and stdin (atoll.worker). Both give the same arrays.
"""

import json
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from .erosion_spec import ErosionInputs


@dataclass
class JobOutcome:
    """What a finished job hands back."""

    result: object  #: an atoll.Island, an atoll.ErosionResult, an atoll.EcosystemResult (EcosystemData from a worker)
    paths: dict = field(default_factory=dict)  #: files written for it
    seconds: float = 0.0  #: how long the run took


_RUNNING = set()
_LOCK = threading.Lock()


def running_jobs():
    """Jobs started in this process and not ended yet."""
    with _LOCK:
        jobs = list(_RUNNING)
    return [job for job in jobs if not job.done]


def cancel_all():
    """Ask every running job to stop (returns at once)."""
    with _LOCK:
        jobs = list(_RUNNING)
        _RUNNING.clear()
    for job in jobs:
        job.cancel()


class EngineJob:
    """One engine run on *spec*; subclasses say which run (``kind``) and how its data crosses to a
    worker. *worker*: run in a child process (*python*: its interpreter, default this one;
    *timeout*: seconds after which it is stopped, default none)."""

    kind = ""

    def __init__(self, spec, worker=False, python=None, timeout=None):
        self.spec = spec
        self.worker = bool(worker)
        self._python = python
        self._timeout = timeout
        self._token = None
        self._process = None
        self._outcome = None
        self._error = None
        self._cancelled = False
        self._started = False
        self._done = threading.Event()

    # -- what a kind of job defines (run in whichever thread or process does the work) --
    @staticmethod
    def compute(spec, token):
        """Runs the engine on *spec* with the cancel token; returns ``(result, paths)``."""
        raise NotImplementedError

    @staticmethod
    def save_spec(spec, path):
        raise NotImplementedError

    @staticmethod
    def load_spec(path):
        raise NotImplementedError

    @staticmethod
    def save_result(outcome, path):
        raise NotImplementedError

    @staticmethod
    def load_result(path):
        raise NotImplementedError

    # -- the controlling side --
    def start(self):
        """Start the run in a daemon thread or a worker process; returns the job at once."""
        if self._started:
            raise RuntimeError(f"this {self.kind} job was already started")
        self._started = True
        with _LOCK:
            _RUNNING.add(self)
        try:
            if self.worker:
                from .worker import WorkerProcess

                self._process = WorkerProcess(self, self._python, self._timeout)
                threading.Thread(target=self._watch, name=f"atoll-{self.kind}-worker", daemon=True).start()
            else:
                from ._atoll import Job

                self._token = Job()
                threading.Thread(target=self._work, name=f"atoll-{self.kind}", daemon=True).start()
        except BaseException:
            with _LOCK:
                _RUNNING.discard(self)
            raise
        return self

    def run(self):
        """Run to the end in the calling thread (a worker still runs in its process); returns
        ``result()``."""
        if self.worker:
            self.start()
            self._done.wait()
        else:
            if self._started:
                raise RuntimeError(f"this {self.kind} job was already started")
            from ._atoll import Job

            self._started = True
            self._token = Job()
            self._work()
        return self.result()

    def _work(self):
        start = time.perf_counter()
        try:
            result, paths = self.compute(self.spec, self._token)
            self._outcome = JobOutcome(result, dict(paths), time.perf_counter() - start)
        except BaseException as err:  # handed to result(), in the caller's thread
            self._error = err
            self._cancelled = type(err).__name__ == "Cancelled" or bool(self._token and self._token.cancelled)
        finally:
            self._done.set()

    def _watch(self):
        try:
            self._outcome = self._process.wait_for_outcome()
        except BaseException as err:
            self._error = err
            self._cancelled = self._process.cancelled
        finally:
            self._done.set()

    @property
    def done(self):
        """Whether the run has ended (finished, failed or cancelled)."""
        return self._done.is_set()

    def poll(self):
        """``(done, progress)``: whether the run has ended, and how far it got (0..1)."""
        done = self._done.is_set()
        if done:
            with _LOCK:
                _RUNNING.discard(self)
            return True, 1.0
        if self._process is not None:
            progress = self._process.progress
        elif self._token is not None:
            progress = self._token.progress
        else:
            progress = 0.0
        return False, float(min(max(progress, 0.0), 1.0))

    @property
    def progress(self):
        return self.poll()[1]

    def wait(self, timeout=None):
        """Wait up to *timeout* s (None: for ever) for the run to end; True if it has."""
        return self._done.wait(timeout)

    def cancel(self, timeout=0.0):
        """Ask the run to stop. Returns at once (or after at most *timeout* s of waiting for the
        run to end); True if it has ended. A cancelled run's result() raises atoll.Cancelled."""
        if self._process is not None:
            self._process.cancel()
        elif self._token is not None:
            self._token.cancel()
        ended = self._done.wait(timeout) if timeout else self._done.is_set()
        if ended:
            with _LOCK:
                _RUNNING.discard(self)
        return ended

    @property
    def cancelled(self):
        """True once a run has ended because it was cancelled."""
        return self._done.is_set() and self._cancelled

    def result(self):
        """The JobOutcome; raises what the run raised. Only once the run has ended."""
        if not self._done.is_set():
            raise RuntimeError(f"the {self.kind} job is still running")
        with _LOCK:
            _RUNNING.discard(self)
        if self._error is not None:
            raise self._error
        return self._outcome


def _text(value):
    return np.array(value)


def _saved_text(data, key):
    return str(data[key][()])


class IslandJob(EngineJob):
    """``atoll.generate_island`` on a scene (a dict or JSON text); the outcome's result is an
    atoll.Island."""

    kind = "island"

    @staticmethod
    def compute(spec, token):
        from . import generate_island  # through the package: what a caller (or a test) put there

        return generate_island(spec, job=token), {}

    @staticmethod
    def save_spec(spec, path):
        from .scene import _to_json

        np.savez(path, scene=_text(_to_json(spec)))

    @staticmethod
    def load_spec(path):
        if str(path).endswith(".json"):  # a scene file
            with open(path, encoding="utf-8") as f:
                return f.read()
        with np.load(path, allow_pickle=False) as data:
            return _saved_text(data, "scene")

    @staticmethod
    def save_result(outcome, path):
        island = outcome.result
        np.savez(
            path,
            height=island.height,
            regions=island.regions,
            coral=island.coral,
            xtilde=island.xtilde,
            origin=np.array(island.origin),
            cell_size=np.array(island.cell_size),
            water_level=np.array(island.water_level),
            center=np.array(island.center),
            seconds=np.array(outcome.seconds),
        )

    @staticmethod
    def load_result(path):
        from .island import Island

        with np.load(path, allow_pickle=False) as d:
            island = Island(
                height=d["height"],
                regions=d["regions"],
                coral=d["coral"],
                xtilde=d["xtilde"],
                origin=tuple(float(v) for v in d["origin"]),
                cell_size=tuple(float(v) for v in d["cell_size"]),
                water_level=float(d["water_level"]),
                center=tuple(float(v) for v in d["center"]),
            )
            return JobOutcome(island, {}, float(d["seconds"]))


# The fields of an atoll.ErosionResult (its constructor's keyword arguments), by how they cross.
_RESULT_ARRAYS = (
    "height",
    "erosion",
    "deposition",
    "density",
    "voxel_erosion",
    "voxel_deposition",
    "voxel_material",
    "mesh_vertices",
    "mesh_faces",
    "vertex_erosion",
    "vertex_deposition",
)
_RESULT_VALUES = ("preset", "representation", "report", "scene", "voxel_size")
_RESULT_TUPLES = ("origin", "cell_size", "voxel_origin")


class ErosionJob(EngineJob):
    """``atoll.erode`` on ``erosion_spec.ErosionInputs``, writing the files of the result that the
    inputs ask for; the outcome's result is an atoll.ErosionResult, its paths those files."""

    kind = "erosion"

    @staticmethod
    def compute(spec, token):
        from . import erode, write_erosion_outputs  # through the package, as generate_island

        result = erode(spec.scene, job=token, **spec.kwargs())
        paths = {}
        if spec.output is not None and (result.density is not None or spec.write_height_outputs):
            folder, stem = spec.output
            paths = dict(write_erosion_outputs(result, folder, stem))
        return result, paths

    @staticmethod
    def save_spec(spec, path):
        from .scene import _to_json

        arrays = {"scene": _text(_to_json(spec.scene)), "write_height_outputs": np.array(spec.write_height_outputs)}
        for name in ("height", "origin", "cell_size", "mesh_vertices", "mesh_faces"):
            value = getattr(spec, name)
            if value is not None:
                arrays[name] = np.asarray(value)
        if spec.output is not None:
            arrays["output"] = np.array([str(spec.output[0]), str(spec.output[1])])
        np.savez(path, **arrays)

    @staticmethod
    def load_spec(path):
        with np.load(path, allow_pickle=False) as d:
            values = {name: d.get(name) for name in ("height", "mesh_vertices", "mesh_faces")}
            for name in ("origin", "cell_size", "output"):
                if name in d:
                    values[name] = tuple(float(v) for v in d[name]) if name != "output" else tuple(str(v) for v in d[name])
            return ErosionInputs(scene=_saved_text(d, "scene"), write_height_outputs=bool(d["write_height_outputs"]), **values)

    @staticmethod
    def save_result(outcome, path):
        result = outcome.result
        meta = {name: getattr(result, name) for name in _RESULT_VALUES + _RESULT_TUPLES}
        meta.update(paths=outcome.paths, seconds=outcome.seconds)
        arrays = {"json": _text(json.dumps(meta))}
        for name in _RESULT_ARRAYS:
            value = getattr(result, name)
            if value is not None:
                arrays[name] = np.asarray(value)
        paths = list(result.trajectories or [])
        arrays["trajectory_lengths"] = np.array([len(p) for p in paths], dtype=np.int64)
        arrays["trajectory_points"] = (
            np.concatenate([np.asarray(p).reshape(-1, 3) for p in paths]) if paths else np.zeros((0, 3), dtype=np.float32)
        )
        np.savez(path, **arrays)

    @staticmethod
    def load_result(path):
        from .erosion import ErosionResult

        with np.load(path, allow_pickle=False) as d:
            meta = json.loads(_saved_text(d, "json"))
            values = {name: meta[name] for name in _RESULT_VALUES if meta[name] is not None}
            values.update({name: tuple(meta[name]) for name in _RESULT_TUPLES if meta[name] is not None})
            values.update({name: d[name] for name in _RESULT_ARRAYS if name in d})
            lengths, points = d["trajectory_lengths"], d["trajectory_points"]
            ends = np.cumsum(lengths)
            values["trajectories"] = [points[end - n : end] for n, end in zip(lengths, ends, strict=False)]
        return JobOutcome(ErosionResult(**values), meta["paths"], float(meta["seconds"]))


_ECOSYSTEM_GRIDS = ("height", "base_height", "currents")
_ECOSYSTEM_VALUES = ("water_level", "time", "temperature", "section_json")


class EcosystemJob(EngineJob):
    """``atoll.run_ecosystem`` on ``ecosystem.EcosystemInputs``; the outcome's result is an
    atoll.EcosystemResult in a thread, an ``ecosystem.EcosystemData`` (the same names, plain data)
    from a worker."""

    kind = "ecosystem"

    @staticmethod
    def compute(spec, token):
        from . import run_ecosystem  # through the package, as generate_island

        return run_ecosystem(spec.scene, job=token, **spec.kwargs()), {}

    @staticmethod
    def save_spec(spec, path):
        from .scene import _to_json

        arrays = {"scene": _text(_to_json(spec.scene))}
        for name in ("height", "origin", "cell_size", "mask"):
            value = getattr(spec, name)
            if value is not None:
                arrays[name] = np.asarray(value)
        np.savez(path, **arrays)

    @staticmethod
    def load_spec(path):
        from .ecosystem import EcosystemInputs

        with np.load(path, allow_pickle=False) as d:
            values = {name: d[name] for name in ("height", "mask") if name in d}
            values.update({name: tuple(float(v) for v in d[name]) for name in ("origin", "cell_size") if name in d})
            return EcosystemInputs(scene=_saved_text(d, "scene"), **values)

    @staticmethod
    def save_result(outcome, path):
        result = outcome.result
        materials = dict(result.materials)
        objects = list(result.objects)
        meta = {name: getattr(result, name) for name in _ECOSYSTEM_VALUES}
        meta.update(
            origin=list(result.origin),
            cell_size=list(result.cell_size),
            materials=list(materials),
            objects=[{k: v for k, v in o.items() if k != "points"} for o in objects],
            reports=list(result.reports),
            type_colors={k: list(v) for k, v in result.type_colors.items()},
            seconds=outcome.seconds,
        )
        arrays = {"json": _text(json.dumps(meta))}
        arrays.update({name: np.asarray(getattr(result, name)) for name in _ECOSYSTEM_GRIDS})
        arrays.update({f"material_{k}": np.asarray(values) for k, values in enumerate(materials.values())})
        points = [np.asarray(o["points"], dtype=np.float64).reshape(-1, 2) for o in objects]
        arrays["point_counts"] = np.array([len(p) for p in points], dtype=np.int64)
        arrays["points"] = np.concatenate(points) if points else np.zeros((0, 2))
        np.savez(path, **arrays)

    @staticmethod
    def load_result(path):
        from .ecosystem import EcosystemData

        with np.load(path, allow_pickle=False) as d:
            meta = json.loads(_saved_text(d, "json"))
            counts = d["point_counts"]
            ends = np.cumsum(counts)
            points = d["points"]
            objects = [dict(o, points=points[end - n : end]) for o, n, end in zip(meta["objects"], counts, ends, strict=True)]
            data = EcosystemData(
                **{name: d[name] for name in _ECOSYSTEM_GRIDS},
                materials={name: d[f"material_{k}"] for k, name in enumerate(meta["materials"])},
                origin=tuple(meta["origin"]),
                cell_size=tuple(meta["cell_size"]),
                objects=objects,
                reports=meta["reports"],
                type_colors={k: tuple(v) for k, v in meta["type_colors"].items()},
                **{name: meta[name] for name in _ECOSYSTEM_VALUES},
            )
        return JobOutcome(data, {}, float(meta["seconds"]))


#: Job kinds by name (the worker's first argument).
KINDS = {job.kind: job for job in (IslandJob, ErosionJob, EcosystemJob)}
