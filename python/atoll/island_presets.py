"""Island presets: the three stages of Darwin's sequence the thesis builds on (§2.2: a fringing
reef on a young volcanic island, a barrier reef across a lagoon from a sinking island, an atoll
whose volcano lies below the water), and the artist's own presets saved as JSON files.

A preset is the ``island`` section of a scene (rings, profile, wind, subsidence, coral,
resistance): ``island_preset(name)`` gives a whole scene dict built on ``atoll.default_scene()``.
Nothing here loads the native engine except through *base_scene*'s caller.

The built-in rings keep the hand-drawn shape of the default sketch's rings, each scaled about the
island centre so that its mean radius (the angle average the engine reads the profile at,
``atoll.profile_landmarks``) is the preset's: the profiles' landmarks fall where they put them.
"""

import copy
import json
import os

import numpy as np

from .profile_landmarks import ring_mean_radii
from .sketch import RING_LAYERS, scene_centre

#: Format tag of a saved preset file.
PRESET_FORMAT = "atoll-island-preset"
PRESET_VERSION = 1

_BUILT_IN = {
    "fringing_reef": {
        "label": "Fringing Reef",
        "description": "A young volcanic island with its reef attached to the shore: a narrow, shallow lagoon (λ = 0)",
        # Mean radii [m] of the island, beach, lagoon, reef and abyss rings.
        "radii": (900.0, 960.0, 1060.0, 1250.0, 1900.0),
        "profile": [
            [0.0, 520.0],
            [300.0, 420.0],
            [600.0, 220.0],
            [850.0, 40.0],
            [900.0, 4.0],
            [960.0, -1.0],
            [1010.0, -1.8],
            [1060.0, -2.0],
            [1150.0, -1.5],
            [1250.0, -3.0],
            [1400.0, -40.0],
            [1600.0, -200.0],
            [1900.0, -450.0],
            [2300.0, -700.0],
            [2700.0, -800.0],
        ],
        "subsidence": 0.0,
        "coral": {"lagoon_depth": 2.0, "back_reef_depth": 1.5},
    },
    "barrier_reef": {
        "label": "Barrier Reef",
        "description": "A sinking island inside a wide lagoon, the reef crest far from the shore (λ = 0.5)",
        "radii": None,  # the default sketch's rings (mean radii 420, 520, 1 052, 1 253, 1 906 m)
        "profile": None,  # the default scene's
        "subsidence": 0.5,
        "coral": {"lagoon_depth": 8.0, "back_reef_depth": 3.0},
    },
    "atoll": {
        "label": "Atoll",
        "description": "The volcano has sunk below the water: a ring of reef around a central lagoon (λ = 0.2)",
        "radii": (250.0, 320.0, 1150.0, 1330.0, 1950.0),
        # λ scales heights towards the water level (eq. 2.6) and never sinks land below it: the
        # atoll's volcano is drawn under the water.
        "profile": [
            [0.0, -16.0],
            [250.0, -14.0],
            [320.0, -13.0],
            [700.0, -12.0],
            [1150.0, -10.0],
            [1250.0, -5.0],
            [1330.0, -8.0],
            [1450.0, -60.0],
            [1650.0, -220.0],
            [1950.0, -450.0],
            [2300.0, -700.0],
            [2700.0, -800.0],
        ],
        "subsidence": 0.2,
        "coral": {"lagoon_depth": 9.0, "back_reef_depth": 4.0},
    },
}


class PresetError(ValueError):
    """A preset that cannot be read or saved; the message names the file and the problem."""


def island_preset_names():
    """The built-in presets' names, in Darwin's order."""
    return tuple(_BUILT_IN)


def island_preset_label(name):
    """``(label, description)`` of a built-in preset."""
    preset = _BUILT_IN[name]
    return preset["label"], preset["description"]


def _scaled_rings(scene, radii):
    """The scene's rings, each scaled about the island centre so that its mean radius (the one
    the engine reads the profile at, ``atoll.profile_landmarks``) is *radii*'s."""
    rings = scene["island"]["rings"]
    centre = np.asarray(scene_centre(scene))
    means = ring_mean_radii(scene)
    out = []
    for ring, radius, mean in zip(rings, radii, means, strict=True):
        scaled = centre + (np.asarray(ring["points"], dtype=np.float64) - centre) * (radius / mean)
        out.append({"region": ring["region"], "points": np.round(scaled, 3).tolist(), "closed": True})
    return out


def island_preset(name, base_scene):
    """The scene dict of built-in preset *name*, on *base_scene* (``atoll.default_scene()``):
    its rings, profile, subsidence and coral depths replace the base scene's; the wind strokes,
    resistances and grid stay. Raises KeyError naming the presets for an unknown name."""
    if name not in _BUILT_IN:
        raise KeyError(f"no island preset '{name}' (the presets are {', '.join(_BUILT_IN)})")
    preset = _BUILT_IN[name]
    scene = copy.deepcopy(base_scene)
    island = scene["island"]
    if preset["radii"] is not None:
        island["rings"] = _scaled_rings(scene, preset["radii"])
    if preset["profile"] is not None:
        island["profile"] = {"points": copy.deepcopy(preset["profile"])}
    island["subsidence"] = preset["subsidence"]
    island.setdefault("coral", {}).update(preset["coral"])
    return scene


def save_island_preset(path, scene, name=None):
    """Writes the island section of *scene* as a preset file at *path* (JSON, replaced
    atomically); returns the path. Raises PresetError naming the path when it cannot be written."""
    if "island" not in scene:
        raise PresetError(f"'{path}': the scene has no island section to save")
    document = {
        "format": PRESET_FORMAT,
        "version": PRESET_VERSION,
        "name": name or os.path.splitext(os.path.basename(path))[0],
        "island": scene["island"],
    }
    partial = f"{path}.partial"
    try:
        with open(partial, "w", encoding="utf-8") as file:
            json.dump(document, file, indent=1)
        os.replace(partial, path)
    except OSError as err:
        raise PresetError(f"'{path}': cannot write the preset: {err.strerror or err}") from None
    finally:
        if os.path.exists(partial):
            os.remove(partial)
    return path


def load_island_preset(path, base_scene):
    """The scene dict of a saved preset: its island section on *base_scene*. Raises PresetError
    naming the file for a file that is missing, not JSON, not a preset or of a newer version
    (the engine's validate_scene then checks the island itself)."""
    try:
        with open(path, encoding="utf-8") as file:
            document = json.load(file)
    except OSError as err:
        raise PresetError(f"'{path}': cannot read the preset: {err.strerror or err}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise PresetError(f"'{path}': not a preset file (not JSON: {err})") from None
    if not isinstance(document, dict) or document.get("format") != PRESET_FORMAT:
        raise PresetError(f'\'{path}\': not an Atoll island preset (no "format": "{PRESET_FORMAT}")')
    version = document.get("version")
    if not isinstance(version, int) or version > PRESET_VERSION:
        raise PresetError(f"'{path}': preset version {version!r}; this Atoll reads version {PRESET_VERSION}")
    island = document.get("island")
    if not isinstance(island, dict):
        raise PresetError(f"'{path}': the preset has no island section")
    missing = [key for key in ("rings", "profile") if key not in island]
    if missing:
        raise PresetError(f"'{path}': the preset's island has no {' or '.join(missing)}")
    if [ring.get("region") for ring in island["rings"] if isinstance(ring, dict)] != list(RING_LAYERS):
        raise PresetError(f"'{path}': the preset's rings must be {', '.join(RING_LAYERS)}, in that order")
    scene = copy.deepcopy(base_scene)
    scene["island"].update(copy.deepcopy(island))
    return scene


def preset_files(directory):
    """``{name: path}`` of the preset files (``*.json``) in *directory*, sorted by name; empty
    when the folder does not exist."""
    try:
        names = sorted(entry for entry in os.listdir(directory) if entry.endswith(".json"))
    except OSError:
        return {}
    return {os.path.splitext(entry)[0]: os.path.join(directory, entry) for entry in names}
