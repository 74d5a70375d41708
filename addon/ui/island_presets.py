"""Island presets in the sidebar: apply one of Darwin's three stages (``atoll.island_presets``) or
one of the artist's own to the sketch, save the sketch and the island parameters as a preset, and
remove a saved one.

The artist's presets are JSON files in Blender's user presets folder
(``scripts/presets/atoll/island``; ``ATOLL_ISLAND_PRESETS`` names another folder).
"""

import os
import re
import traceback

import bpy
from bpy.props import StringProperty

from .. import engine, profile_ticks, sketch, view_fit
from .ops import _engine_poll
from .props import PARAMETER_NAMES, parameter_values

#: A saved preset's name: letters, digits, spaces, "-" and "_".
_NAME = re.compile(r"^[\w][\w \-]{0,62}$")
# Blender keeps no reference to the strings of dynamic enum items: these lists do, one per
# callback (a list shared by two menus would free the strings of the one drawn first).
_PRESET_ITEMS = []
_USER_ITEMS = []


def preset_directory(create=False):
    """The folder of the artist's island presets."""
    folder = os.environ.get("ATOLL_ISLAND_PRESETS")
    if folder:
        if create:
            os.makedirs(folder, exist_ok=True)
        return folder
    return bpy.utils.user_resource("SCRIPTS", path=os.path.join("presets", "atoll", "island"), create=create)


def _presets_module():
    return engine.get().island_presets


def _preset_items(self, context):
    if not engine.available():
        _PRESET_ITEMS[:] = [("", "(engine missing)", "The Atoll engine is missing; reinstall the extension")]
        return _PRESET_ITEMS
    presets = _presets_module()
    items = []
    for index, name in enumerate(presets.island_preset_names()):
        label, description = presets.island_preset_label(name)
        items.append((name, label, description, "", index))
    for index, (name, path) in enumerate(presets.preset_files(preset_directory()).items()):
        items.append((f"file:{name}", name, f"Your preset ({path})", "FILE", 100 + index))
    _PRESET_ITEMS[:] = items
    return _PRESET_ITEMS


def _user_preset_items(self, context):
    if not engine.available():
        _USER_ITEMS[:] = [("", "(engine missing)", "The Atoll engine is missing; reinstall the extension")]
        return _USER_ITEMS
    items = [(name, name, path) for name, path in _presets_module().preset_files(preset_directory()).items()]
    _USER_ITEMS[:] = items or [("", "(none)", "No saved island presets")]
    return _USER_ITEMS


def preset_scene(atoll, preset):
    """The scene dict of a preset: a built-in name, or ``file:<name>`` for a saved one."""
    base = atoll.default_scene()
    if preset.startswith("file:"):
        name = preset[len("file:") :]
        path = atoll.island_presets.preset_files(preset_directory()).get(name)
        if path is None:
            raise atoll.island_presets.PresetError(f"no saved island preset '{name}' in {preset_directory()}")
        return atoll.island_presets.load_island_preset(path, base)
    return atoll.island_presets.island_preset(preset, base)


def _set_sidebar(settings, values):
    # The photic depth first: the reef depths follow it (props._keep_reef_in_photic_zone).
    for name in sorted(values, key=lambda n: n != "photic_depth"):
        if name in PARAMETER_NAMES and name not in ("resolution", "size"):
            setattr(settings, name, values[name])


class ATOLL_OT_apply_island_preset(bpy.types.Operator):
    """Redraw the Atoll sketch with an island preset and set the island parameters to its values"""

    bl_idname = "atoll.apply_island_preset"
    bl_label = "Island Preset"
    bl_options = {"REGISTER", "UNDO"}

    preset: bpy.props.EnumProperty(name="Preset", description="The island to draw", items=_preset_items)

    @classmethod
    def poll(cls, context):
        if not _engine_poll(cls):
            return False
        if context.mode != "OBJECT":
            cls.poll_message_set("Switch to Object Mode to apply a preset")
            return False
        return True

    def execute(self, context):
        try:
            atoll = engine.load()
            scene = preset_scene(atoll, self.preset)
            atoll.validate_scene(scene)
            atoll.sketch.sketch_strokes(scene)
        except Exception as err:  # nothing has changed yet
            self.report({"ERROR"}, f"Cannot apply the preset: {err}")
            return {"CANCELLED"}
        target = sketch.find_sketch(context)
        if target is not None and not sketch.has_atoll_layers(target):
            target = None
        try:
            if target is None:
                from .. import scene_build

                target = sketch.create_sketch(scene, atoll.REGION_COLOURS, scene_build.ensure_collection(context.scene))
                low, high = sketch.sketch_bounds(target)
                centre = tuple(0.5 * (a + b) for a, b in zip(low, high, strict=True))
                view_fit.fit_views(context, centre, max(high[0] - low[0], high[1] - low[1]))
            else:
                sketch.write_sketch(target, scene, atoll.REGION_COLOURS, context.scene.frame_current)
                profile_ticks.refresh_if_shown(target, context.scene.frame_current)
        except atoll.sketch.SketchError as err:
            self.report({"ERROR"}, f"Cannot apply the preset: {err}")
            return {"CANCELLED"}
        except Exception as err:
            traceback.print_exc()
            self.report({"ERROR"}, f"Cannot apply the preset: {type(err).__name__}: {err}")
            return {"CANCELLED"}
        settings = getattr(context.scene, "atoll", None)
        if settings is not None:
            _set_sidebar(settings, atoll.sketch.scene_parameters(scene, grid=False))
        label = self.preset[len("file:") :] if self.preset.startswith("file:") else self.preset.replace("_", " ")
        self.report({"INFO"}, f"'{target.name}' now draws the {label} preset: press Island from Sketch")
        return {"FINISHED"}


class ATOLL_OT_save_island_preset(bpy.types.Operator):
    """Save the Atoll sketch and the island parameters of the sidebar as an island preset"""

    bl_idname = "atoll.save_island_preset"
    bl_label = "Save Island Preset"
    bl_options = {"REGISTER"}

    name: StringProperty(name="Name", description="Name of the preset (letters, digits, spaces, - and _)", default="My Island")

    @classmethod
    def poll(cls, context):
        if not _engine_poll(cls):
            return False
        if sketch.find_sketch(context) is None:
            cls.poll_message_set("Select the Atoll Sketch to save")
            return False
        return True

    def invoke(self, context, event):
        return context.window_manager.invoke_props_dialog(self)

    def execute(self, context):
        name = self.name.strip()
        if not _NAME.match(name):
            self.report({"ERROR"}, f"Preset name '{self.name}': use letters, digits, spaces, - and _ (at most 63)")
            return {"CANCELLED"}
        try:
            atoll = engine.load()
            obj = sketch.find_sketch(context)
            settings = context.scene.atoll
            data = sketch.read_sketch_local(obj, context.scene.frame_current)
            scene = atoll.sketch.scene_from_sketch(data, parameter_values(settings), atoll.default_scene())
            atoll.validate_scene(scene)
            path = os.path.join(preset_directory(create=True), f"{name}.json")
            replaced = os.path.exists(path)
            atoll.island_presets.save_island_preset(path, scene, name)
        except Exception as err:
            self.report({"ERROR"}, f"Cannot save the preset: {err}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"{'Replaced' if replaced else 'Saved'} island preset '{name}' ({path})")
        return {"FINISHED"}


class ATOLL_OT_remove_island_preset(bpy.types.Operator):
    """Delete one of your saved island presets"""

    bl_idname = "atoll.remove_island_preset"
    bl_label = "Remove Island Preset"
    bl_options = {"REGISTER"}

    preset: bpy.props.EnumProperty(name="Preset", description="The saved preset to delete", items=_user_preset_items)

    @classmethod
    def poll(cls, context):
        return _engine_poll(cls)

    def invoke(self, context, event):
        return context.window_manager.invoke_confirm(self, event)

    def execute(self, context):
        path = _presets_module().preset_files(preset_directory()).get(self.preset)
        if not path:
            self.report({"ERROR"}, f"No saved island preset '{self.preset}'")
            return {"CANCELLED"}
        try:
            os.remove(path)
        except OSError as err:
            self.report({"ERROR"}, f"Cannot remove '{path}': {err.strerror or err}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"Removed island preset '{self.preset}'")
        return {"FINISHED"}


def draw_presets(layout):
    """The sidebar row: the preset menu, save and remove."""
    row = layout.row(align=True)
    row.operator_menu_enum("atoll.apply_island_preset", "preset", text="Island Preset", icon="PRESET")
    row.operator("atoll.save_island_preset", text="", icon="ADD")
    row.operator_menu_enum("atoll.remove_island_preset", "preset", text="", icon="REMOVE")


CLASSES = [ATOLL_OT_apply_island_preset, ATOLL_OT_save_island_preset, ATOLL_OT_remove_island_preset]
