"""Show Profile Landmarks: draw, on the sketch's profile, where each ring's landmark is (the
profile point at the ring's mean radius, which lands on the ring in every direction), as the
locked layer ``profile_ticks`` (``addon.profile_ticks``)."""

import bpy

from .. import engine, profile_ticks, sketch
from .ops import _engine_poll


class ATOLL_OT_update_profile_ticks(bpy.types.Operator):
    """Mark on the sketch's profile the point that lands on each ring: the profile is read at the rings' mean radii"""

    bl_idname = "atoll.update_profile_ticks"
    bl_label = "Show Profile Landmarks"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        if not _engine_poll(cls):
            return False
        obj = sketch.find_sketch(context)
        if obj is None or not sketch.has_atoll_layers(obj):
            cls.poll_message_set("No Atoll sketch: create one with New Island Sketch")
            return False
        return True

    def execute(self, context):
        obj = sketch.find_sketch(context)
        frame = context.scene.frame_current
        try:  # nothing changes until the sketch is read and the engine takes its island
            atoll = engine.load()
            scene = sketch.scene_from_sketch(obj, {}, atoll.default_scene(), frame)
            try:
                atoll.validate_scene(scene)
            except Exception as err:  # the engine's refusal, named by the layer that drew it
                raise ValueError(atoll.sketch.explain_scene_error(err)) from err
            ticks = profile_ticks.update_profile_ticks(obj, scene, frame, atoll.REGION_COLOURS)
        except Exception as err:
            self.report({"ERROR"}, f"Cannot show the profile landmarks of '{obj.name}': {err}")
            return {"CANCELLED"}
        radii = ", ".join(f"{t['radius']:.0f}" for t in ticks)
        self.report({"INFO"}, f"Profile landmarks (mean ring radii) at {radii} m, on layer '{profile_ticks.LAYER_NAME}'")
        return {"FINISHED"}


CLASSES = [ATOLL_OT_update_profile_ticks]
