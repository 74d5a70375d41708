"""The spec of an erosion run from plain values: the scene dict that an artist's parameters make
(only what differs from the preset), the flow they choose, the checks that refuse absurd counts
before anything starts, and the run's inputs. Nothing here loads the native engine except
``check_counts``, which reads the engine's limits (``atoll.LIMITS``).
"""

import copy
import json
import math
import os
import re
from dataclasses import dataclass

import numpy as np

from .sketch import CURRENTS_LAYER, WIND_LAYER

#: Flat parameter names -> keys of a preset's ``erosion.particle`` section.
PARTICLE_KEYS = (
    ("particle_radius", "radius"),
    ("particle_density", "density"),
    ("restitution", "restitution"),
    ("erosion_factor", "erosion"),
    ("deposition_factor", "deposition"),
    ("capacity", "capacity"),
)


class ErosionSpecError(ValueError):
    """A value of the spec makes no sense; the message says what to fix."""


@dataclass
class ErosionInputs:
    """Everything one ``atoll.erode`` call takes, as plain data.

    ``output``: ``(folder, stem)`` to write the files of a volumetric result into (by the job,
    after the run), or None; ``write_height_outputs`` writes those of a height-based one too.
    """

    scene: dict
    height: np.ndarray = None  #: float32 (ny, nx) [m], or None for the preset's own terrain
    origin: tuple = None  #: world (x0, y0) of sample [0, 0] [m]
    cell_size: tuple = None  #: (dx, dy) [m]
    output: tuple = None
    write_height_outputs: bool = False
    mesh_vertices: np.ndarray = None  #: float (n, 3) world [m]: the terrain of the "mesh" representation
    mesh_faces: np.ndarray = None  #: int (m, 3) triangles

    def kwargs(self):
        """The keyword arguments of ``atoll.erode`` besides the scene."""
        out = {"height": self.height, "origin": self.origin, "cell_size": self.cell_size}
        if self.mesh_vertices is not None:
            out["mesh"] = (self.mesh_vertices, self.mesh_faces)
        return out


def _tidy(value):
    """The shortest decimal that rounds to the same float32 (Blender and other hosts store floats in
    single precision): 0.3, not 0.30000001192092896."""
    return float(str(np.float32(value)))


def preset_values(preset):
    """Flat parameter values (``particles``, ``iterations``, ``particle_radius`` ...) of a preset
    dict (``atoll.erosion_preset``)."""
    erosion = preset.get("erosion", {})
    particle = erosion.get("particle", {})
    values = {"particles": int(erosion.get("particles", 100)), "iterations": int(erosion.get("iterations", 10))}
    for name, key in PARTICLE_KEYS:
        if key in particle:
            values[name] = float(particle[key])
    return values


def preset_tooltip(preset):
    """One line about a preset: its description, representation and place in the thesis."""
    description = preset.get("description", "")
    thesis = preset.get("thesis", "")
    representation = (preset.get("terrain") or {}).get("representation", "")
    return " ".join(part for part in (description, f"({representation}; {thesis})" if thesis else "") if part)


def check_counts(particles, iterations):
    """Refuse particle counts that make no sense or pass the engine's limits, saying why."""
    from ._atoll import LIMITS

    per_iteration, most_iterations, most = LIMITS["particles_per_iteration"], LIMITS["iterations"], LIMITS["particles"]
    if particles < 1:
        raise ErosionSpecError(f"Particles per iteration is {particles}: at least 1 is needed for any erosion")
    if iterations < 1:
        raise ErosionSpecError(f"Iterations is {iterations}: at least 1 is needed for any erosion")
    if particles > per_iteration:
        raise ErosionSpecError(f"Particles per iteration is {particles:,}: at most {per_iteration:,}")
    if iterations > most_iterations:
        raise ErosionSpecError(f"Iterations is {iterations:,}: at most {most_iterations:,}")
    if particles * iterations > most:
        raise ErosionSpecError(
            f"{particles:,} particles × {iterations:,} iterations = {particles * iterations:,} particles: "
            f"at most {most:,} in one run"
        )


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


def parse_overrides(text):
    """Extra keys of the erosion section written as JSON text: a dict ({} for empty text)."""
    text = (text or "").strip()
    if not text:
        return {}
    try:
        value = json.loads(text)
    except ValueError as err:
        raise ErosionSpecError(f"Advanced overrides: not valid JSON ({err})") from None
    if not isinstance(value, dict):
        raise ErosionSpecError('Advanced overrides: must be a JSON object, e.g. {"max_steps": 500}')
    return value


def still_flow():
    """Flow overrides for still air and still water."""
    return {"air": {"kind": "none"}, "water": {"kind": "none"}}


def strokes_flow(strokes, width, speed, vertical_width=0.0):
    """A "strokes" flow (docs/erosion.md): the flow runs along each (n, 3) polyline from its first
    point to its last at *speed* [m/s], over a band of *width* [m] (*vertical_width*: its vertical
    extent [m], 0 for the width)."""
    width = float(width)
    if not (width > 0.0):
        raise ErosionSpecError(f"Flow width is {width} m: it must be positive")
    return {
        "kind": "strokes",
        "vertical_width": float(vertical_width),
        "strokes": [
            {"points": np.asarray(points, dtype=np.float64).tolist(), "width": width, "speed": float(speed)} for points in strokes
        ],
    }


def vdb_flow(path, grid="vel", medium="water"):
    """Flow overrides replacing the *medium*'s flow ("air" or "water") by a velocity grid of a VDB
    file (world coordinates)."""
    if not os.path.isfile(path):
        raise ErosionSpecError(f"Flow from a VDB file: '{path}' does not exist")
    return {medium: {"kind": "vdb", "path": path, "grid": grid or "vel"}}


def _without_other_kinds(base, patch):
    """*base* without the emitter or flows that *patch* replaces by another kind (their keys belong
    to the old kind), so that a merge of *patch* does not mix them."""
    base = copy.deepcopy(base)
    pairs = [(base, patch, "emitter")]
    if isinstance(base.get("flow"), dict) and isinstance(patch.get("flow"), dict):
        pairs += [(base["flow"], patch["flow"], medium) for medium in ("air", "water")]
    for owner, other, key in pairs:
        old, new = owner.get(key), other.get(key)
        if isinstance(old, dict) and isinstance(new, dict) and "kind" in new and new["kind"] != old.get("kind"):
            owner.pop(key)
    # the voxels asked for replace the scaled ones as a whole (cells or a cell size alone says it)
    terrain, asked = base.get("terrain"), patch.get("terrain")
    if isinstance(terrain, dict) and isinstance(asked, dict) and {"cells", "cell_size"} & set(asked):
        terrain.pop("cells", None)
        terrain.pop("cell_size", None)
    return base


def erosion_scene(values, preset, water_level, flow=None, overrides=None, scaled=None):
    """The scene dict of a run: ``{"erosion": {"preset": name, ...}}``.

    *values* are the flat parameters (particles, iterations, seed, particle_radius ...; also
    ``show_trajectories`` with ``trajectory_count``, and ``terrain`` 'MESH' for the mesh itself
    whatever the preset's representation); *preset* the preset dict. Particle parameters equal
    (in float32) to the preset's are left out, so that the scene says only what changed; counts,
    seed and water level are always written. *flow*: ``{"air": ..., "water": ...}`` overrides (a
    medium left out keeps the preset's flow), or None. *overrides*: extra keys of the erosion
    section (a dict, merged last). *scaled*: the preset scaled to the terrain
    (``atoll.erosion_scale.scale_preset(...).section``), under everything the parameters change:
    a particle parameter that differs from the preset's, a flow or an override is used as given.
    """
    ours = preset_values(preset)
    section = {
        "preset": preset["name"],
        "particles": int(values["particles"]),
        "iterations": int(values["iterations"]),
        "seed": int(values.get("seed", 0)),
        "water_level": _tidy(water_level),
    }
    if scaled:
        section.update(copy.deepcopy({key: value for key, value in scaled.items() if key not in section}))
    particle = dict(section.get("particle", {}))
    for name, key in PARTICLE_KEYS:
        if name not in values:
            continue
        value = _tidy(values[name])
        if name not in ours or _tidy(ours[name]) != value:
            particle[key] = value
    if particle:
        section["particle"] = particle
    if flow:
        section.setdefault("flow", {}).update(copy.deepcopy(flow))  # a medium's flow replaces the scaled one
    trajectories = int(values.get("trajectory_count", 0)) if values.get("show_trajectories") else 0
    if trajectories > 0:
        section["record_trajectories"] = trajectories
    if values.get("terrain") == "MESH":
        section["terrain"] = {"representation": "mesh"}
    scene = {"erosion": section}
    if overrides:
        scene["erosion"] = merge_patch(_without_other_kinds(section, overrides), overrides)
    return scene


def explain_flow_error(error):
    """The message of an engine error, also naming the sketch layer that drew the flow stroke its
    ``path`` points at (``erosion.flow.air.strokes[2].points``); read from the path, not the text."""
    path = getattr(error, "path", None) or ""
    match = re.match(r"^erosion\.flow\.(air|water)\.strokes\[(\d+)\]", path)
    if match:
        layer = WIND_LAYER if match.group(1) == "air" else CURRENTS_LAYER
        return f"Layer '{layer}', stroke {match.group(2)} ({error})"
    return str(error)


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
    """'Eroded 12.3 m³, deposited 11.9 m³, 0.4 m³ still in suspension' (+ what left the terrain), then,
    where the report has them, what the terrain could not take (``not_applied``: a removal that
    found less matter than asked, a deposit with no room; signed) and the sediment the particles
    carried at emission (``emitted``)."""
    text = (
        f"Eroded {_volume(report.get('detached', 0.0))}, deposited {_volume(report.get('deposited', 0.0))}, "
        f"{_volume(report.get('suspended', 0.0))} still in suspension"
    )
    lost = float(report.get("lost", 0.0))
    if lost > 0.0:
        text += f", {_volume(lost)} carried off the terrain"
    if report.get("not_applied") is not None:
        text += f", {_volume(report['not_applied'])} not applied"
    if report.get("emitted") is not None:
        text += f", {_volume(report['emitted'])} carried in at emission"
    return text
