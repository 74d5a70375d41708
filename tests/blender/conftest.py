"""Run the add-on under the real `bpy` module.

Puts the built engine (build/python) and the repository root (for the `addon`
package) on sys.path, imports bpy before anything else, and gives every test a
fresh empty file with the add-on registered.
"""

import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
for path in (ROOT, os.path.join(ROOT, "build", "python")):
    if path not in sys.path:
        sys.path.insert(0, path)

_PLAIN_SYS_PATH = list(sys.path)
import bpy  # noqa: E402  (bpy first, then everything that may load native code)
import pytest  # noqa: E402

import addon  # noqa: E402

# Importing bpy puts Blender's script folders on sys.path (scripts/modules holds Blender's
# own `bpy` package, which needs `_bpy`). Tests elsewhere that hand sys.path to a child
# Python as PYTHONPATH would then import the wrong `bpy` there, so these folders are on
# sys.path only while a Blender test runs.
_BLENDER_SYS_PATH = list(sys.path)
_BLENDER_ONLY = [p for p in _BLENDER_SYS_PATH if p not in _PLAIN_SYS_PATH]


def _hide_blender_paths():
    sys.path[:] = [p for p in sys.path if p not in _BLENDER_ONLY]


def _show_blender_paths():
    sys.path[:] = _BLENDER_SYS_PATH + [p for p in sys.path if p not in _BLENDER_SYS_PATH]


_hide_blender_paths()
_exit_status = 0


@pytest.fixture(autouse=True)
def atoll_addon():
    """Empty file (factory settings) with the add-on registered; unregistered afterwards."""
    _show_blender_paths()
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    addon.register()
    try:
        yield addon
    finally:
        addon.unregister()
        _hide_blender_paths()


@pytest.fixture
def atoll():
    from addon import engine

    return engine.get()


@pytest.fixture
def sketch_object(atoll_addon):
    """The default Atoll sketch, created through the operator."""
    assert bpy.ops.atoll.new_island_sketch() == {"FINISHED"}
    return bpy.data.objects["Atoll Sketch"]


def pytest_sessionfinish(session, exitstatus):
    global _exit_status
    _exit_status = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    # bpy 4.5 as a module can hang or crash while tearing down the interpreter; the
    # exit status must be pytest's, so leave right after pytest has reported.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(_exit_status)
