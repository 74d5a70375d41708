"""Atoll: turn grease-pencil sketches into coral-reef islands rendered in Cycles.

Blender extension (4.5 LTS and 5.0). The engine is the separate `atoll` package
(shipped as a wheel); this add-on reads sketches and meshes into plain data, calls the
engine and writes meshes, attributes and materials. Registering loads no native code:
the engine's libraries load when a job first runs.
"""

import bpy

from . import engine, erosion_build
from .ui import erosion_stack_ops, island_presets, ops, panel, pref, profile_ticks_op, props, wind_strokes

bl_info = {
    "name": "Atoll",
    "author": "Atoll developers",
    "version": (0, 1, 0),
    "blender": (4, 5, 0),
    "location": "3D View > Sidebar > Atoll",
    "description": "Turn grease-pencil sketches into coral-reef islands",
    "category": "Add Mesh",
}

# Registration order; unregister walks it backwards.
_MODULES = (props, pref, ops, island_presets, wind_strokes, profile_ticks_op, erosion_stack_ops, panel)


def _classes():
    return [cls for module in _MODULES for cls in module.CLASSES]


@bpy.app.handlers.persistent
def _keep_volumes_with_the_file(filepath, *_):
    """save_pre: the eroded volumes of an unsaved file go next to the .blend it is saved as."""
    erosion_build.keep_volumes_with_the_file(filepath, pref.export_directory())


def register():
    for cls in _classes():
        bpy.utils.register_class(cls)
    props.register_scene_properties()
    if _keep_volumes_with_the_file not in bpy.app.handlers.save_pre:
        bpy.app.handlers.save_pre.append(_keep_volumes_with_the_file)


def unregister():
    engine.cancel_jobs()  # a job still running belongs to an operator that is going away
    if _keep_volumes_with_the_file in bpy.app.handlers.save_pre:
        bpy.app.handlers.save_pre.remove(_keep_volumes_with_the_file)
    props.unregister_scene_properties()
    for cls in reversed(_classes()):
        if getattr(cls, "is_registered", True):
            bpy.utils.unregister_class(cls)
