"""Add-on preferences: where terrains are exported, and the engine's status."""

import bpy
from bpy.props import BoolProperty, StringProperty

from .. import engine

# The add-on's root package: "addon" in tests, "bl_ext.<repo>.atoll" as an extension.
ADDON_PACKAGE = __package__.rpartition(".")[0]


class AtollPreferences(bpy.types.AddonPreferences):
    """Preferences of the Atoll extension."""

    bl_idname = ADDON_PACKAGE

    export_directory: StringProperty(
        name="Export Folder",
        description="Default folder for exported island terrains (EXR, PNG, PLY); " "// means relative to the .blend file",
        default="//atoll_export",
        subtype="DIR_PATH",
    )

    use_worker_process: BoolProperty(
        name="Run jobs in a separate process",
        description="Run islands and erosions in a child Python process (python -m atoll.worker) instead of "
        "Blender's: slower to start, but not even a native failure can take this Blender session down",
        default=False,
    )

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "export_directory")
        layout.prop(self, "use_worker_process")
        if engine.available():
            atoll = engine.get()
            state = "loaded" if engine.loaded() else "loads when a job first runs"
            layout.label(text=f"Engine ({state}): {getattr(atoll, '__file__', 'atoll')}", icon="CHECKMARK")
        else:
            layout.label(text=f"Engine missing: {engine.import_error()}", icon="ERROR")


def get_preferences(context=None):
    """The add-on's preferences, or None when it was registered without being enabled
    as an add-on (tests call ``register()`` directly)."""
    context = bpy.context if context is None else context
    preferences = getattr(context, "preferences", None)
    addon = preferences.addons.get(ADDON_PACKAGE) if preferences is not None else None
    return getattr(addon, "preferences", None)


def export_directory(context=None):
    """The folder exports go to by default."""
    preferences = get_preferences(context)
    return preferences.export_directory if preferences is not None else "//atoll_export"


def use_worker_process(context=None):
    """Whether jobs run in a child process (off when preferences are missing)."""
    preferences = get_preferences(context)
    return bool(preferences.use_worker_process) if preferences is not None else False


CLASSES = [AtollPreferences]
