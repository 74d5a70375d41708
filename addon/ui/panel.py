"""Sidebar panel (3D View > Sidebar > Atoll)."""

import textwrap

import bpy

from .. import ecosystem_build, ecosystem_inputs, engine, sketch
from .erosion_stack_ops import draw_erosion_stack
from .island_presets import draw_presets
from .layout import draw_ecosystem_events, draw_ecosystem_parameters, draw_erosion_parameters, draw_parameters
from .wind_strokes import draw_wind_strokes


class ATOLL_PT_island(bpy.types.Panel):
    """Sketch an island, set its parameters and generate it."""

    bl_label = "Atoll Island"
    bl_idname = "ATOLL_PT_island"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Atoll"

    def draw(self, context):
        layout = self.layout
        if not engine.available():
            box = layout.box()
            box.alert = True
            box.label(text="Atoll engine not installed", icon="ERROR")
            for line in _wrap(engine.import_error() or "", 40):
                box.label(text=line)
            box.label(text="Reinstall the Atoll extension for this platform")
        layout.operator("atoll.new_island_sketch", icon="GREASEPENCIL")
        draw_presets(layout)
        layout.operator("atoll.update_profile_ticks", icon="DRIVER_DISTANCE")

        settings = getattr(context.scene, "atoll", None)
        if settings is not None:
            column = layout.column()
            column.use_property_split = True
            column.use_property_decorate = False
            draw_parameters(column, settings, sections=("grid",))
            column.prop(settings, "vertical_exaggeration", text="Exaggeration")

        layout.operator("atoll.island_from_sketch", icon="MESH_GRID")
        if settings is not None and settings.last_stats:
            layout.label(text=f"Last: {settings.last_stats}", icon="INFO")
        layout.operator("atoll.export_island", icon="EXPORT")
        help_column = layout.column(align=True)
        help_column.scale_y = 0.8
        help_column.label(text="Draw rings in top view (Numpad 7),", icon="QUESTION")
        help_column.label(text="the profile in front view (Numpad 1);")
        help_column.label(text="tweak the result in the redo panel (F9)")


class _SubPanel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Atoll"
    bl_parent_id = "ATOLL_PT_island"
    bl_options = {"DEFAULT_CLOSED"}
    section = ""

    @classmethod
    def poll(cls, context):
        return getattr(context.scene, "atoll", None) is not None

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        draw_parameters(layout, context.scene.atoll, sections=(self.section,))


class ATOLL_PT_coral(_SubPanel, bpy.types.Panel):
    """Coral growth parameters."""

    bl_label = "Coral"
    bl_idname = "ATOLL_PT_coral"
    section = "coral"


class ATOLL_PT_wind(_SubPanel, bpy.types.Panel):
    """Wind parameters of the strokes without their own, and each stroke's."""

    bl_label = "Wind"
    bl_idname = "ATOLL_PT_wind"
    section = "wind"

    def draw(self, context):
        _SubPanel.draw(self, context)
        draw_wind_strokes(self.layout, context)


class ATOLL_PT_resistance(_SubPanel, bpy.types.Panel):
    """Resistance of each band to the wind deformation."""

    bl_label = "Resistance"
    bl_idname = "ATOLL_PT_resistance"
    section = "resistance"


class ATOLL_PT_erosion(bpy.types.Panel):
    """Erode the active mesh with particles: preset, parameters, flow and the last mass balance."""

    bl_label = "Erosion"
    bl_idname = "ATOLL_PT_erosion"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Atoll"
    bl_parent_id = "ATOLL_PT_island"

    @classmethod
    def poll(cls, context):
        return getattr(context.scene, "atoll_erosion", None) is not None

    def draw(self, context):
        layout = self.layout
        settings = context.scene.atoll_erosion
        column = layout.column()
        column.use_property_split = True
        column.use_property_decorate = False
        draw_erosion_parameters(column, settings)
        if settings.flow_source == "SKETCH" and engine.available():
            flow_sketch = sketch.find_flow_sketch(context)
            if flow_sketch is None or flow_sketch.data.layers.get(sketch.layers().CURRENTS_LAYER) is None:
                layout.operator("atoll.add_currents_layer", icon="GREASEPENCIL")

        obj = context.active_object
        if obj is None or obj.type != "MESH":
            layout.label(text="Select a mesh to erode", icon="INFO")
        layout.operator("atoll.erode", icon="MOD_OCEAN")
        draw_erosion_stack(layout, context)
        if _running("erosion"):
            layout.label(text="Eroding… (Esc cancels)", icon="TIME")
        if settings.last_balance:
            for index, line in enumerate(_wrap(settings.last_balance, 40)):
                layout.label(text=line, icon="INFO" if index == 0 else "BLANK1")


class ATOLL_PT_ecosystem(bpy.types.Panel):
    """Grow environmental objects on the active mesh: definitions, the loop, currents, the mask, the last run."""

    bl_label = "Ecosystem"
    bl_idname = "ATOLL_PT_ecosystem"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Atoll"
    bl_parent_id = "ATOLL_PT_island"

    @classmethod
    def poll(cls, context):
        return getattr(context.scene, "atoll_ecosystem", None) is not None

    def draw(self, context):
        layout = self.layout
        settings = context.scene.atoll_ecosystem
        column = layout.column()
        column.use_property_split = True
        column.use_property_decorate = False
        draw_ecosystem_parameters(column, settings)
        obj = context.active_object
        if engine.available() and settings.use_current_strokes:
            currents_sketch, _layer = ecosystem_inputs.currents_layer(context)
            if currents_sketch is None and sketch.find_sketch(context) is not None:
                layout.operator("atoll.add_currents_layer", icon="GREASEPENCIL")
        if obj is not None and obj.type == "MESH" and settings.use_fitness_mask:
            if ecosystem_build.has_fitness_mask(obj):
                layout.label(text=f"Fitness mask: '{ecosystem_build.MASK_ATTRIBUTE}' of '{obj.name}'", icon="MOD_MASK")
            else:
                layout.operator("atoll.add_fitness_mask", icon="MOD_MASK")
        layout.prop(settings, "show_materials")
        if obj is None or obj.type != "MESH":
            layout.label(text="Select a terrain mesh", icon="INFO")
        layout.operator("atoll.grow_ecosystem", icon="OUTLINER_OB_POINTCLOUD")
        if _running("ecosystem"):
            layout.label(text="Growing… (Esc cancels)", icon="TIME")
        if settings.last_summary:
            for index, line in enumerate(_wrap(settings.last_summary, 40)):
                layout.label(text=line, icon="INFO" if index == 0 else "BLANK1")


class ATOLL_PT_ecosystem_events(bpy.types.Panel):
    """The geomorphic events of the ecosystem: water level, subsidence, storms, temperature."""

    bl_label = "Events"
    bl_idname = "ATOLL_PT_ecosystem_events"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Atoll"
    bl_parent_id = "ATOLL_PT_ecosystem"
    bl_options = {"DEFAULT_CLOSED"}

    @classmethod
    def poll(cls, context):
        return getattr(context.scene, "atoll_ecosystem", None) is not None

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        draw_ecosystem_events(layout, context.scene.atoll_ecosystem)


def _running(kind):
    """Whether a job of *kind* ('erosion', 'ecosystem') is running."""
    return any(getattr(job, "kind", kind) == kind for job in engine.running_jobs())


def _wrap(text, width):
    return textwrap.wrap(text, width, break_long_words=False, break_on_hyphens=False)


CLASSES = [
    ATOLL_PT_island,
    ATOLL_PT_coral,
    ATOLL_PT_wind,
    ATOLL_PT_resistance,
    ATOLL_PT_erosion,
    ATOLL_PT_ecosystem,
    ATOLL_PT_ecosystem_events,
]
