"""Per-stroke wind in the sidebar: each stroke of the sketch's wind layer with its strength and
width, and the operator that gives a stroke its own values (or hands it back to the sidebar's).

The values live on the strokes themselves, as stroke attributes of the wind layer's drawing
(``addon.sketch.WIND_OWN``, ``WIND_STRENGTH``, ``WIND_WIDTH``), so they travel with the sketch,
its undo steps and its saved presets.
"""

import bpy
from bpy.props import BoolProperty, IntProperty

from .. import sketch
from .props import wind_strength_property, wind_width_property


def _sketch_with_wind(context):
    obj = sketch.find_sketch(context)
    if obj is None or not sketch.has_atoll_layers(obj):
        return None, None
    return obj, sketch.wind_drawing(obj, context.scene.frame_current)


class ATOLL_OT_wind_stroke(bpy.types.Operator):
    """Give one wind stroke its own strength and width, or let it take the sidebar's again"""

    bl_idname = "atoll.wind_stroke"
    bl_label = "Wind Stroke"
    bl_options = {"REGISTER", "UNDO"}

    stroke: IntProperty(name="Stroke", description="Index of the stroke in the wind layer (drawing order)", min=0)
    own: BoolProperty(
        name="Own Values", description="Use this stroke's strength and width instead of the sidebar's", default=True
    )
    strength: wind_strength_property("Strength", "Displacement (m) of the terrain on this wind stroke")
    width: wind_width_property("Width σ", "Width σ (m) of the band this wind stroke affects")

    @classmethod
    def poll(cls, context):
        _, drawing = _sketch_with_wind(context)
        if drawing is None or drawing.attributes.domain_size("CURVE") <= 0:
            cls.poll_message_set("The Atoll sketch has no wind strokes")
            return False
        return True

    def invoke(self, context, event):
        obj, _ = _sketch_with_wind(context)
        parameters = sketch.read_wind_parameters(obj, context.scene.frame_current)
        own = parameters[self.stroke] if self.stroke < len(parameters) else None
        settings = context.scene.atoll
        self.own = True
        self.strength = own["strength"] if own else settings.wind_strength
        self.width = own["width"] if own else settings.wind_width
        return context.window_manager.invoke_props_dialog(self)

    def execute(self, context):
        _, drawing = _sketch_with_wind(context)
        values = {"strength": self.strength, "width": self.width} if self.own else None
        try:
            sketch.write_wind_parameters(drawing, {self.stroke: values})
        except ValueError as err:
            self.report({"ERROR"}, str(err))
            return {"CANCELLED"}
        obj, _ = _sketch_with_wind(context)
        obj.data.update_tag()
        if values is None:
            self.report({"INFO"}, f"Wind stroke {self.stroke} takes the sidebar's strength and width")
        else:
            self.report({"INFO"}, f"Wind stroke {self.stroke}: strength {self.strength:g} m, width {self.width:g} m")
        return {"FINISHED"}


def draw_wind_strokes(layout, context):
    """One row per wind stroke: its values, whose they are, and a button to edit them."""
    obj, drawing = _sketch_with_wind(context)
    if drawing is None:
        return
    parameters = sketch.read_wind_parameters(obj, context.scene.frame_current)
    if not parameters:
        layout.label(text="No wind strokes: draw some on the 'wind' layer", icon="INFO")
        return
    settings = context.scene.atoll
    column = layout.column(align=True)
    column.label(text="Strokes (the values above are the default):")
    for index, own in enumerate(parameters):
        strength, width = (own["strength"], own["width"]) if own else (settings.wind_strength, settings.wind_width)
        row = column.row(align=True)
        text = f"{index}: {strength:g} m, σ {width:g} m" + ("" if own else " (default)")
        row.label(text=text, icon="FORCE_WIND" if own else "BLANK1")
        button = row.operator("atoll.wind_stroke", text="", icon="PREFERENCES")
        button.stroke = index


CLASSES = [ATOLL_OT_wind_stroke]
