"""Erosion presets scaled to another terrain (plain Python, no engine).

A preset is written for its own synthetic terrain (Table 5.1): ``terrain.cells`` × ``terrain.cell_size``
metres. On any other terrain its lengths are meaningless as they stand: a 20 m rain drop on a 1 m rock
swallows the rock. ``scale_preset`` maps a preset onto a terrain's world bounds:

* lengths (particle ``radius``, ``radius_max``, emitter ``jitter``, ``above_ground``, ``band``,
  ``depth``, ``offset``, ``height_above_water``, flow-stroke ``width`` and ``vertical_width``, the
  meander ``wavenumber``'s wavelength, the voxel ``cell_size``) are multiplied by the scale s, the
  ratio of the terrain's longer horizontal side to the preset's [1];
* coordinates (source positions, stroke points, areas, a rain ``altitude``, the water level) keep
  their place as fractions of the preset's terrain, mapped into the target's bounds: x and y by
  each side's ratio, z by the ratio of the vertical extents for volumetric presets (whose terrain
  has a height, ``cells[2]`` × ``cell_size``) and by s for height-field presets;
* the critical shear stress τ_c follows the radius: τ = (v/R)^n (eq. 5.3) falls by s^n for the
  same speeds on a radius s times larger, so τ_c is multiplied by s^-n (the karst's threshold,
  which lets only fast impacts dissolve the hard limestone, keeps that meaning);
* speeds, densities, time steps and dimensionless factors stay (they are not lengths).

``radius_warnings`` checks a particle radius against the terrain (a warning above
``RADIUS_WARN_FRACTION`` of its smaller horizontal side, a refusal above ``RADIUS_REFUSE_FRACTION``)
and ``run_warnings`` reads a finished run's report (nothing detached).
"""

import copy
import math
from dataclasses import dataclass, field

import numpy as np

from .erosion_spec import ErosionSpecError

#: A particle radius above this fraction of the terrain's smaller horizontal side is warned about [1].
RADIUS_WARN_FRACTION = 0.10
#: ... and refused above this one [1].
RADIUS_REFUSE_FRACTION = 0.50

#: The engine's defaults of emitter lengths a preset may leave out [m] (native/include/atoll/erosion/Emitters.h):
#: they belong to the preset's scale too. tests/python/test_emitter_length_defaults.py runs the engine
#: with each key left out and with this value written, and requires the same bits.
EMITTER_LENGTH_DEFAULTS = {"coast": {"band": 10.0, "depth": 2.0}, "surface": {"offset": 0.5}}
#: Emitter keys that are lengths [m], by emitter kind.
EMITTER_LENGTHS = {
    "rain": ("height_above_water",),
    "source": ("jitter", "above_ground"),
    "coast": ("band", "depth"),
    "surface": ("offset",),
    "stroke": ("jitter",),
}
#: Representations whose terrain is made of voxels (their cell size is the voxel size).
VOLUMETRIC = ("density_voxels", "binary_voxels", "implicit")


@dataclass
class ScaledPreset:
    """A preset mapped onto a terrain: the erosion-section keys that say so, and how.

    ``section`` is a patch of the scene's ``erosion`` section (``particle``, ``emitter``, ``flow``,
    ``terrain``); ``water_level`` the preset's water level mapped into the terrain [m] (used where
    the caller has no water level of its own); ``radius`` the scaled particle radius [m].
    """

    scale: float  #: s: terrain's longer horizontal side / the preset's [1]
    preset_extent: tuple  #: (x, y, z or None) of the preset's own terrain [m]
    low: tuple  #: the terrain's world bounds [m]
    high: tuple
    section: dict = field(default_factory=dict)
    water_level: float = 0.0
    radius: float = 0.0

    def describe(self):
        """One line for a report: 'Scaled to the terrain (× 0.001): particle radius 0.02 m'."""
        return f"Scaled to the terrain (× {self.scale:.3g}): particle radius {self.radius:.3g} m"


def preset_extent(preset):
    """``(x, y, z or None)`` extent of a preset's own terrain [m]: ``cells`` × ``cell_size`` (z only
    for a terrain of voxels, whose ``cells`` has three entries)."""
    terrain = preset.get("terrain") or {}
    cells = list(terrain.get("cells") or [100, 100])
    cell = float(terrain.get("cell_size", 1.0))
    if len(cells) < 2 or not (cell > 0.0):
        raise ErosionSpecError(f"preset '{preset.get('name', '?')}': its terrain has no extent (cells {cells}, cell {cell})")
    z = float(cells[2]) * cell if len(cells) >= 3 else None
    return float(cells[0]) * cell, float(cells[1]) * cell, z


def terrain_bounds(vertices):
    """World bounds ``(low, high)`` of (n, 3) points [m]."""
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    if len(v) == 0 or not np.isfinite(v).all():
        raise ErosionSpecError("the terrain has no finite vertices to scale a preset to")
    return tuple(float(c) for c in v.min(axis=0)), tuple(float(c) for c in v.max(axis=0))


class _Map:
    """Preset coordinates -> terrain coordinates."""

    def __init__(self, extent, low, high):
        ex, ey, ez = extent
        self.low, self.high = low, high
        tx, ty, tz = (high[k] - low[k] for k in range(3))
        if not (tx > 0.0 and ty > 0.0):
            raise ErosionSpecError("the terrain has no horizontal extent to scale a preset to")
        self.scale = max(tx, ty) / max(ex, ey)
        self.sx, self.sy = tx / ex, ty / ey
        # volumetric presets have a height: z keeps its fraction of it; else lengths' scale
        self.sz = tz / ez if (ez and tz > 0.0) else self.scale

    def x(self, v):
        return self.low[0] + float(v) * self.sx

    def y(self, v):
        return self.low[1] + float(v) * self.sy

    def z(self, v):
        return self.low[2] + float(v) * self.sz

    def point(self, p):
        p = [float(c) for c in p]
        out = [self.x(p[0]), self.y(p[1])]
        if len(p) >= 3:
            out.append(self.z(p[2]))
        return out

    def length(self, v):
        return float(v) * self.scale


def _scaled_emitter(emitter, m):
    e = copy.deepcopy(emitter or {})
    kind = e.get("kind", "")
    for key, value in EMITTER_LENGTH_DEFAULTS.get(kind, {}).items():
        e.setdefault(key, value)
    for key in EMITTER_LENGTHS.get(kind, ()):
        if key in e:
            e[key] = m.length(e[key])
    if "position" in e:
        e["position"] = m.point(e["position"])
    if "points" in e:
        e["points"] = [m.point(p) for p in e["points"]]
    if "area" in e:
        e["area"] = [m.point(p[:2]) for p in e["area"]]
    if "altitude" in e:
        e["altitude"] = m.z(e["altitude"])
    return e


def _scaled_flow(flow, m):
    """The lengths of a medium's flow scaled; None when it has none (uniform, none, vdb, stable_fluids,
    terrain_wind: the wind's radii are relief lengths on purpose, docs/erosion.md)."""
    if not isinstance(flow, dict):
        return None
    kind = flow.get("kind")
    if kind == "meander":  # speed * (0, sin(k x), 0): the wavelength 2π/k is a length
        out = copy.deepcopy(flow)
        out["wavenumber"] = float(flow.get("wavenumber", 1.0)) / m.scale
        return out
    if kind == "strokes":
        out = copy.deepcopy(flow)
        if "vertical_width" in out:
            out["vertical_width"] = m.length(out["vertical_width"])
        for stroke in out.get("strokes", []):
            stroke["points"] = [m.point(p) for p in stroke.get("points", [])]
            if "width" in stroke:
                stroke["width"] = m.length(stroke["width"])
        return out
    return None


def scale_preset(preset, low, high, grid_terrain=False):
    """Map *preset* (a dict, ``atoll.erosion_preset``) onto a terrain with world bounds *low*..*high* [m].

    *grid_terrain*: the terrain is given as heights (a mesh sampled, an island's grid) and erodes in
    the preset's representation; a volumetric one then gets the preset's voxel size scaled (so the
    particle radius keeps its size in voxels, as Table 5.1 gives it) and ``cells`` over the terrain
    (the engine chooses the layers). A terrain eroded as a mesh has no cells. Returns a ScaledPreset.
    """
    low = tuple(float(c) for c in low)
    high = tuple(float(c) for c in high)
    extent = preset_extent(preset)
    m = _Map(extent, low, high)
    erosion = preset.get("erosion") or {}
    particle = erosion.get("particle") or {}
    section = {}
    scaled_particle = {"radius": m.length(particle.get("radius", 1.0))}  # the engine's default R is 1 m
    if "radius_max" in particle:
        scaled_particle["radius_max"] = m.length(particle["radius_max"])
    if particle.get("critical_shear"):
        # tau = (v / R)^n (eq. 5.3): the same impacts on a radius s times larger shear s^-n as much,
        # so the threshold follows, and what eroded on the preset's terrain erodes on this one.
        exponent = particle.get("shear_exponent", 0.5)
        scaled_particle["critical_shear"] = float(particle["critical_shear"]) * m.scale**-exponent
    section["particle"] = scaled_particle
    emitter = preset.get("emitter")
    if emitter:
        scaled = _scaled_emitter(emitter, m)
        if scaled != emitter:
            section["emitter"] = scaled
    flows = {}
    for medium in ("air", "water"):
        scaled = _scaled_flow((preset.get("flow") or {}).get(medium), m)
        if scaled is not None:
            flows[medium] = scaled
    if flows:
        section["flow"] = flows
    terrain = preset.get("terrain") or {}
    if grid_terrain and terrain.get("representation") in VOLUMETRIC:
        cell = m.length(terrain.get("cell_size", 1.0))
        cells = [max(2, int(round((high[k] - low[k]) / cell)) + 1) for k in (0, 1)]
        section["terrain"] = {"cell_size": cell, "cells": cells}
    radius = max(scaled_particle["radius"], scaled_particle.get("radius_max", 0.0))
    return ScaledPreset(
        scale=m.scale,
        preset_extent=extent,
        low=low,
        high=high,
        section=section,
        water_level=m.z(erosion.get("water_level", 0.0)),
        radius=radius,
    )


def radius_warnings(radius, low, high):
    """Warnings about a particle radius [m] on a terrain with world bounds *low*..*high* [m]: a list
    (empty when it is small enough). Raises ErosionSpecError above RADIUS_REFUSE_FRACTION of the
    terrain's smaller horizontal side: every particle would take a large part of it."""
    side = min(float(high[0]) - float(low[0]), float(high[1]) - float(low[1]))
    radius = float(radius)
    if not (side > 0.0) or not math.isfinite(radius):
        return []
    fraction = radius / side
    if fraction > RADIUS_REFUSE_FRACTION:
        raise ErosionSpecError(
            f"Particle radius {radius:.3g} m is {100 * fraction:.0f} % of the terrain's smaller side ({side:.3g} m), "
            f"more than {100 * RADIUS_REFUSE_FRACTION:.0f} %: each particle would take a large part of the terrain; "
            "use a smaller radius (or Scale to Terrain)"
        )
    if fraction > RADIUS_WARN_FRACTION:
        return [
            f"Particle radius {radius:.3g} m is {100 * fraction:.0f} % of the terrain's smaller side ({side:.3g} m): "
            "each particle changes a large part of the terrain"
        ]
    return []


def edge_warnings(radius, vertices, faces):
    """A warning when a particle radius [m] is under half the median edge of a mesh eroded as itself:
    few contacts then reach a vertex, and the run changes little."""
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(f) == 0:
        return []
    edges = np.linalg.norm(v[f[:, [1, 2, 0]]] - v[f], axis=2).ravel()
    median = float(np.median(edges))
    if float(radius) < 0.5 * median:
        return [
            f"Particle radius {float(radius):.3g} m is under half the mesh's median edge ({median:.3g} m): "
            "few contacts reach a vertex; subdivide the mesh or use a larger radius"
        ]
    return []


def run_warnings(report):
    """Warnings about a finished run, from its report: a list (empty when it eroded something)."""
    detached = float(report.get("detached", 0.0))
    if not detached > 0.0:
        contacts = int(report.get("contacts", 0))
        why = "no particle reached the ground" if contacts == 0 else f"{contacts} contacts detached no matter"
        return [f"The run eroded nothing (0 m³ detached: {why}); check the sources, the radius or the water level"]
    return []
