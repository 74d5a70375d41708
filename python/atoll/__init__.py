"""Atoll: coral reef islands and underwater terrains from sketches.

The engine is native (``_atoll``); this package is its Python face: plain data in
(scene dicts, numpy arrays), numpy arrays and files out. See docs/python-api.md.
"""

from ._atoll import LIMITS, Cancelled, Job
from .erosion import EROSION_PRESETS, ErosionResult, erode, erosion_preset, resolve_erosion, write_erosion_outputs
from .island import Island, generate_island, heightfield_mesh, write_outputs
from .regions import REGION_COLOURS, REGION_IDS, REGIONS, RESISTANCE_BANDS, RING_REGIONS
from .scene import SCENE_VERSION, SceneError, default_scene, load_scene, normalize_scene, save_scene, validate_scene
from .terrain import sky_exposure, vdb_summary, write_height_vdb

__version__ = "0.1.0"

__all__ = [
    "Cancelled",
    "EROSION_PRESETS",
    "ErosionResult",
    "Island",
    "Job",
    "LIMITS",
    "REGIONS",
    "REGION_COLOURS",
    "REGION_IDS",
    "RESISTANCE_BANDS",
    "RING_REGIONS",
    "SCENE_VERSION",
    "SceneError",
    "default_scene",
    "erode",
    "erosion_preset",
    "generate_island",
    "heightfield_mesh",
    "load_scene",
    "normalize_scene",
    "resolve_erosion",
    "save_scene",
    "sky_exposure",
    "validate_scene",
    "vdb_summary",
    "write_erosion_outputs",
    "write_height_vdb",
    "write_outputs",
]
