"""Scene files: plain JSON-able dicts with a documented schema (docs/scene-file.md)."""

import json
import math
import os

from . import _atoll
from .files import staged_files

#: Raised for any bad scene value: a ValueError whose ``path`` is the JSON path of the bad value
#: ("island.rings[2].points[7]"), ``detail`` what is wrong with it, and message "path: detail".
SceneError = _atoll.InputError


def scene_error(path, detail):
    """A SceneError about the value at ``path``, as the engine raises them."""
    error = SceneError(f"{path}: {detail}")
    error.path, error.detail = path, detail
    return error


#: Newest scene-file version this Atoll reads and writes.
SCENE_VERSION = _atoll.SCENE_VERSION
#: The sections a scene document may hold, in the order `atoll run` runs them.
SCENE_SECTIONS = _atoll.SCENE_SECTIONS


def _check_finite(value, path):
    """JSON has no NaN or infinity: name the field that holds one instead of failing to parse."""
    if isinstance(value, float) and not math.isfinite(value):
        raise scene_error(path or "scene", f"must be a finite number, got {value}")
    if isinstance(value, dict):
        for key, item in value.items():
            _check_finite(item, f"{path}.{key}" if path else str(key))
    elif isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            _check_finite(item, f"{path}[{i}]")


def _given_grid(height, origin, cell_size):
    """``(height float32 C-contiguous or None, origin, cell_size)`` as the engine's runs take a
    given height grid (origin (0, 0) and cells of 1 m unless given). Raises InputError for NaN or
    infinite heights."""
    if height is not None:
        import numpy as np

        height = np.ascontiguousarray(height, dtype=np.float32)
        if not np.isfinite(height).all():
            raise _atoll.InputError("height: contains NaN or infinite values")
    origin = tuple(origin) if origin is not None else (0.0, 0.0)
    cell_size = tuple(cell_size) if cell_size is not None else (1.0, 1.0)
    return height, origin, cell_size


def _to_json(scene):
    if isinstance(scene, str):
        return scene
    if not isinstance(scene, dict):
        raise scene_error("scene", f"must be a dict or JSON text, got {type(scene).__name__}")
    _check_finite(scene, "")
    try:
        return json.dumps(scene, allow_nan=False, default=_plain)
    except (TypeError, ValueError) as err:
        raise scene_error("scene", f"cannot be written as JSON: {err}") from None


def _plain(value):
    """numpy scalars and arrays in a scene dict become plain numbers and lists."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not a scene value")


def default_scene() -> dict:
    """The built-in default scene: a hand-drawn-looking atoll with a barrier reef and one wind stroke."""
    return json.loads(_atoll.default_scene_json())


def normalize_scene(scene: dict | str) -> dict:
    """Parses a scene dict (or JSON text), migrating an older version, and returns it with every
    field of its island section written out and its other sections as given."""
    return json.loads(_atoll.normalize_scene_json(_to_json(scene)))


def validate_scene(scene: dict | str) -> list[str]:
    """Checks every section of a scene (as `atoll validate`), without running it; raises
    SceneError naming the first bad value. Returns one line per section."""
    return list(_atoll.check_scene(_to_json(scene)))


def load_scene(path: str | os.PathLike) -> dict:
    """Reads and validates a scene file; returns it as a dict with every field written."""
    path = os.fspath(path)
    try:
        with open(path, "rb") as f:
            data = f.read()  # bytes: the engine names the line and column of a bad byte
    except OSError as err:
        raise OSError(f"cannot read scene file '{path}': {err.strerror}") from None
    scene = json.loads(_atoll.normalize_scene_json(data))
    validate_scene(scene)
    return scene


def save_scene(scene: dict | str, path: str | os.PathLike) -> None:
    """Writes a scene dict as a scene file (every field written).

    The scene is validated before the file is touched, and written under a temporary name that
    replaces the file only when complete: a bad scene or a failed write leaves it as it was.
    """
    text = _atoll.normalize_scene_json(_to_json(scene)) + "\n"
    _atoll.check_scene(text)  # every value of every section, not only the syntax
    path = os.fspath(path)
    with (
        staged_files(os.path.dirname(os.path.abspath(path))) as out,
        open(out.stage(os.path.basename(path)), "w", encoding="utf-8") as f,
    ):
        f.write(text)
