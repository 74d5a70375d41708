"""Access to the `atoll` engine package, which the extension ships as a wheel.

The add-on must register (and show a clear message in its panel) even when the
engine is missing, so nothing imports `atoll` at module level except through here.
Importing `atoll` loads no native code (its names load on first use); `load()` loads
the native engine, which the add-on asks for only when a job runs.
"""

import importlib
import os
import re
import sys

_atoll = None
_import_error = None


class EngineMissingError(RuntimeError):
    """The `atoll` engine package could not be imported."""


def _load():
    global _atoll, _import_error
    if _atoll is not None or _import_error is not None:
        return
    try:
        module = importlib.import_module("atoll")
        # A legacy install of this add-on in a folder named `atoll` would shadow the
        # engine; recognise the engine by its API rather than by its name.
        if "generate_island" not in getattr(module, "__all__", ()):
            raise ImportError(f"the module found as 'atoll' ({getattr(module, '__file__', '?')}) " "is not the Atoll engine")
        _atoll = module
    except Exception as err:  # ImportError, or a native library that fails to load
        _import_error = _python_mismatch() or f"{type(err).__name__}: {err}"


def _engine_pythons(dirs=None):
    """The Python versions ("3.11") the engine at hand is built for; empty when unknown.

    Read from the native module's file name in each `atoll` package on sys.path, and from the
    wheel names in the extension's blender_manifest.toml (beside this file, or one folder up).
    """
    found = set()
    try:
        if dirs is None:
            here = os.path.dirname(os.path.abspath(__file__))
            dirs = [os.path.join(p, "atoll") for p in sys.path if isinstance(p, str)]
            dirs += [here, os.path.dirname(here)]
        for d in dirs:
            if not os.path.isdir(d):
                continue
            for name in os.listdir(d):
                tags = re.findall(r"^_atoll\.cpython-(\d)(\d+)", name)
                if name == "blender_manifest.toml":
                    with open(os.path.join(d, name), encoding="utf-8") as f:
                        tags = re.findall(r"-cp(\d)(\d+)-[^\s\"',]*\.whl", f.read())
                found.update(f"{major}.{minor}" for major, minor in tags)
    except Exception:  # only ever a better message: never fail here
        pass
    return found


def _python_mismatch(dirs=None):
    """A message when the engine is built for another Python than this Blender's, else None."""
    built = _engine_pythons(dirs)
    running = "{}.{}".format(*sys.version_info[:2])
    if not built or running in built:
        return None
    return f"Atoll's engine is built for Python {' / '.join(sorted(built))}; this Blender runs Python {running}"


def available():
    """True when the engine package imports."""
    _load()
    return _atoll is not None


def import_error():
    """Why the engine is unavailable (a one-line message), or None."""
    _load()
    return _import_error


def get():
    """The `atoll` module; raises EngineMissingError with an explanation if missing."""
    _load()
    if _atoll is None:
        raise EngineMissingError(
            "The Atoll engine (Python package 'atoll') is not installed: "
            f"{_import_error}. Reinstall the Atoll extension for this platform."
        )
    return _atoll


def load():
    """The `atoll` module with its native engine loaded; raises EngineMissingError (and the
    panel shows why from then on) if the engine's libraries cannot be loaded."""
    global _atoll, _import_error
    module = get()
    try:
        importlib.import_module(module.__name__ + "._atoll")
    except Exception as err:  # ImportError, or a native library that fails to load
        _atoll, _import_error = None, _python_mismatch() or f"{type(err).__name__}: {err}"
        return get()
    return module


def loaded():
    """True once the native engine is loaded in this process."""
    return _atoll is not None and _atoll.native_loaded()


def running_jobs():
    """The engine's jobs (atoll.jobs) still running in this process."""
    jobs = sys.modules.get(_atoll.__name__ + ".jobs") if _atoll is not None else None
    return jobs.running_jobs() if jobs is not None else []


def cancel_jobs():
    """Ask every running job to stop; returns at once."""
    jobs = sys.modules.get(_atoll.__name__ + ".jobs") if _atoll is not None else None
    if jobs is not None:
        jobs.cancel_all()


def reset():
    """Forget a cached import result, so that the next call tries again."""
    global _atoll, _import_error
    _atoll = None
    _import_error = None
