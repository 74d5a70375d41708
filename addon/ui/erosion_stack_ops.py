"""The erosion stack in the sidebar: the erosions recorded on the active island, in order, each
with a button that removes it (the island is made again from the scene it was built with and the
other steps are applied again; ``addon.erosion_stack``)."""

import bpy
from bpy.props import IntProperty

from .. import engine, erosion_stack, scene_build
from .ops import ISLAND_POINTER, AtollInputError, _engine_poll, apply_plan, plan_scene_island
from .pref import export_directory


class ATOLL_OT_remove_erosion_step(bpy.types.Operator):
    """Remove one erosion from the island's stack: the island is made again and the other erosions applied again"""

    bl_idname = "atoll.remove_erosion_step"
    bl_label = "Remove Erosion Step"
    bl_options = {"REGISTER", "UNDO"}

    index: IntProperty(name="Step", description="Index of the step in the stack (0: the first erosion)", min=0)

    @classmethod
    def poll(cls, context):
        if not _engine_poll(cls):
            return False
        island = erosion_stack.island_of_stack(context)
        if island is None or scene_build.SCENE_PROPERTY not in island:
            cls.poll_message_set("Select an Atoll island with recorded erosions")
            return False
        return True

    def execute(self, context):
        island = erosion_stack.island_of_stack(context)
        steps = erosion_stack.steps_of(island)
        if not 0 <= self.index < len(steps):
            self.report({"ERROR"}, f"'{island.name}' has {len(steps)} erosion steps: there is no step {self.index + 1}")
            return {"CANCELLED"}
        removed = steps.pop(self.index)
        scene = scene_build.stored_scene(island)
        drawn_by = erosion_stack.sketch_of(island)
        try:  # the island it was built from, made again before anything changes
            plan = plan_scene_island(drawn_by.name if drawn_by is not None else island.name, scene, {})
        except AtollInputError as err:
            self.report({"ERROR"}, str(err))
            return {"CANCELLED"}
        except Exception as err:
            self.report({"ERROR"}, f"Atoll failed before changing the scene: {type(err).__name__}: {err}")
            return {"CANCELLED"}
        if drawn_by is None:
            plan.sketch_name = ""  # no sketch made it: the island itself is the target
        rebuilt = apply_plan(context, plan, island_object=island)
        if drawn_by is not None and drawn_by.get(ISLAND_POINTER) != rebuilt:
            drawn_by[ISLAND_POINTER] = rebuilt
        try:
            erosion_stack.apply_steps(context, rebuilt, steps, export_directory(context))
        except erosion_stack.StackError as err:
            self.report({"WARNING"}, str(err))
        kept = f"{len(steps)} erosion{'s' if len(steps) != 1 else ''} applied again" if steps else "no erosion left"
        self.report({"INFO"}, f"Removed '{erosion_stack.step_summary(removed)}' from '{rebuilt.name}': {kept}")
        return {"FINISHED"}


def draw_erosion_stack(layout, context):
    """The stack of the active island: one row per step, with its remove button."""
    if not engine.available():
        return
    island = erosion_stack.island_of_stack(context)
    if island is None:
        return
    box = layout.box()
    box.label(text="Erosion stack (applied again on rebuild):", icon="MODIFIER")
    for index, step in enumerate(erosion_stack.steps_of(island)):
        row = box.row(align=True)
        row.label(text=f"{index + 1}. {erosion_stack.step_summary(step)}")
        button = row.operator("atoll.remove_erosion_step", text="", icon="X")
        button.index = index


CLASSES = [ATOLL_OT_remove_erosion_step]
