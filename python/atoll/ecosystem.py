"""Environmental objects (thesis ch. 3): a scene's "ecosystem" section run on its terrain, the
objects that appeared, fitted their skeleton and survived, and the environment they made
(docs/ecosystem.md, docs/ecosystem-definitions.md)."""

import json
import os
from dataclasses import dataclass, field

import numpy as np

from . import _atoll
from .scene import _given_grid, _to_json

#: What run_ecosystem returns: the environment's grids as numpy views, the objects, the reports.
EcosystemResult = _atoll.EcosystemResult


@dataclass
class EcosystemInputs:
    """Everything one ``run_ecosystem`` call takes besides the job, as plain data (the spec of an
    ``atoll.jobs.EcosystemJob``)."""

    scene: dict | str
    height: np.ndarray | None = None  #: float32 (ny, nx) [m], or None for the section's own terrain
    origin: tuple | None = None  #: world (x0, y0) of sample [0, 0] [m]
    cell_size: tuple | None = None  #: (dx, dy) [m]
    mask: np.ndarray | None = None  #: (ny, nx) in [0, 1], the fitness mask, or None

    def kwargs(self):
        """The keyword arguments of ``run_ecosystem`` besides the scene and the job."""
        return {"height": self.height, "origin": self.origin, "cell_size": self.cell_size, "mask": self.mask}


@dataclass
class EcosystemData:
    """An EcosystemResult as plain data, with the same names for its grids, objects and reports
    (not its erosion passes, preview() or objects_json()): what a worker process hands back
    (``atoll.jobs.EcosystemJob``). ``objects`` are dicts as EcosystemResult.objects gives them, their
    ``points`` (n, 2) float64 arrays."""

    height: np.ndarray
    base_height: np.ndarray
    currents: np.ndarray
    materials: dict
    origin: tuple
    cell_size: tuple
    water_level: float
    time: float
    temperature: float
    objects: list = field(default_factory=list)
    reports: list = field(default_factory=list)
    type_colors: dict = field(default_factory=dict)
    section_json: str = ""


def default_definitions() -> dict:
    """The built-in definitions: the materials and object types of the thesis' figures."""
    return json.loads(_atoll.default_ecosystem_definitions())


def run_ecosystem(
    scene: dict | str,
    height: np.ndarray | None = None,
    origin: tuple[float, float] | None = None,
    cell_size: tuple[float, float] | None = None,
    job: _atoll.Job | None = None,
    threads: int = 0,
    mask: np.ndarray | None = None,
) -> _atoll.EcosystemResult:
    """Runs the "ecosystem" section of a scene (a dict or JSON text; docs/scene-file.md).

    ``height`` (float32 (ny, nx), with ``origin`` and ``cell_size`` in metres) replaces the
    section's terrain: an island, an eroded terrain, any mesh sampled to a grid. ``job`` (an
    ``atoll.Job``) gives progress and cancels between two iterations; the GIL is released.
    ``threads`` caps the worker threads (0: all cores); the result is the same for any value.
    ``mask`` ((ny, nx) values in [0, 1] on the terrain's samples) is the fitness mask λ(p) the
    artist painted: every type's fitness is multiplied by it where objects spawn.
    Raises SceneError naming the bad field (an expression's with its column), atoll.Cancelled.
    """
    height, origin, cell_size = _given_grid(height, origin, cell_size)
    if mask is not None:
        mask = np.ascontiguousarray(mask, dtype=np.float64)
    return _atoll.run_ecosystem(_to_json(scene), height, origin, cell_size, job, int(threads), mask)


def write_ecosystem_outputs(result: _atoll.EcosystemResult, folder: str | os.PathLike, stem: str = "scene") -> dict[str, str]:
    """Writes an EcosystemResult as the CLI does, all files or none: <stem>.objects.json,
    <stem>.ecosystem.exr (height and one channel per material), <stem>.currents.exr,
    <stem>.ecosystem.png and <stem>.ecosystem.json (the section as it ran). Returns the paths by
    kind: {"objects", "exr", "currents", "png", "json"}."""
    paths = _atoll.write_ecosystem_files(result, os.fspath(folder), stem)
    return dict(zip(("objects", "exr", "currents", "png", "json"), paths, strict=False))
