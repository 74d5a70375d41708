"""Atoll: coral reef islands and underwater terrains from sketches.

The engine is native (``_atoll``); this package is its Python face: plain data in
(scene dicts, numpy arrays), numpy arrays and files out. See docs/python-api.md.

``import atoll`` loads no native code: each name below comes from its module on first use
(PEP 562), and the plain-data modules (``atoll.sketch``, ``atoll.erosion_spec``, ``atoll.jobs``
...) need no engine, so a host such as Blender can import the package when it starts and load
the engine's libraries only when a job first runs.
"""

import importlib
import sys

__version__ = "0.1.0"

# Public name -> the module that defines it.
_NAMES = {
    "Cancelled": "_atoll",
    "Job": "_atoll",
    "LIMITS": "_atoll",
    "EcosystemResult": "ecosystem",
    "default_definitions": "ecosystem",
    "run_ecosystem": "ecosystem",
    "write_ecosystem_outputs": "ecosystem",
    "EROSION_PRESETS": "erosion",
    "ErosionResult": "erosion",
    "erode": "erosion",
    "erosion_preset": "erosion",
    "resolve_erosion": "erosion",
    "write_erosion_outputs": "erosion",
    "Island": "island",
    "generate_island": "island",
    "heightfield_mesh": "island",
    "write_outputs": "island",
    "write_erosion_maps": "maps",
    "write_island_maps": "maps",
    "write_maps": "maps",
    "REGIONS": "regions",
    "REGION_COLOURS": "regions",
    "REGION_IDS": "regions",
    "RESISTANCE_BANDS": "regions",
    "RING_REGIONS": "regions",
    "SCENE_SECTIONS": "scene",
    "SCENE_VERSION": "scene",
    "SceneError": "scene",
    "default_scene": "scene",
    "load_scene": "scene",
    "normalize_scene": "scene",
    "save_scene": "scene",
    "validate_scene": "scene",
    "sample_mesh_heights": "terrain",
    "sky_exposure": "terrain",
    "vdb_summary": "terrain",
    "write_height_vdb": "terrain",
}
# The package's modules, also reachable as attributes (``atoll.jobs``).
_MODULES = (
    "ecosystem",
    "erosion",
    "erosion_mesh",
    "erosion_scale",
    "erosion_spec",
    "files",
    "island",
    "island_presets",
    "island_surface",
    "jobs",
    "maps",
    "mesh_grid",
    "profile_landmarks",
    "regions",
    "scene",
    "sketch",
    "terrain",
    "worker",
)

__all__ = sorted(_NAMES)


def __getattr__(name):
    if name in _NAMES:
        value = getattr(importlib.import_module(f".{_NAMES[name]}", __name__), name)
        globals()[name] = value
        return value
    if name in _MODULES:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__) | set(_MODULES))


def native_loaded():
    """Whether the native engine (``atoll._atoll``) is loaded in this process."""
    return f"{__name__}._atoll" in sys.modules
