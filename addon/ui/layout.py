"""How the parameters are laid out, in the sidebar panels and in the operators' redo panels."""

import bpy

from ..ecosystem_inputs import EVENT_FIELDS, EVENT_LABELS
from .props import RESISTANCE_REGIONS


def draw_parameters(layout, owner, sections=("grid", "coral", "wind", "resistance")):
    """Lay out the island parameters of *owner* (scene settings or an operator) in groups."""
    if "grid" in sections:
        column = layout.column(align=True)
        for name in ("resolution", "size", "water_level", "subsidence", "seed"):
            column.prop(owner, name)
    if "coral" in sections:
        column = layout.column(align=True, heading="Coral")
        column.prop(owner, "use_corals")
        for name in ("lagoon_depth", "back_reef_depth", "crest_depth", "photic_depth", "crest_start", "smoothness"):
            column.prop(owner, name)
    if "wind" in sections:
        column = layout.column(align=True, heading="Wind")
        column.prop(owner, "wind_strength", text="Strength")
        column.prop(owner, "wind_width", text="Width σ")
    if "resistance" in sections:
        column = layout.column(align=True, heading="Resistance")
        for key, label in RESISTANCE_REGIONS:
            column.prop(owner, f"resistance_{key}", text=label)


def draw_erosion_parameters(layout, owner, sections=("main", "particle", "water", "flow", "result", "advanced")):
    """Lay out the erosion parameters of *owner* (scene settings or the Erode operator)."""
    if "main" in sections:
        column = layout.column(align=True)
        for name in ("preset", "scale_to_terrain", "particles", "iterations", "seed"):
            column.prop(owner, name)
        row = layout.row(align=True)
        row.prop(owner, "source_at")
        if owner.source_at == "OBJECT":
            layout.prop_search(owner, "source_object", bpy.data, "objects", text="Object")
    if "particle" in sections:
        column = layout.column(align=True, heading="Particle")
        for name, text in (
            ("particle_radius", "Radius"),
            ("particle_density", "Density"),
            ("restitution", "Restitution"),
            ("erosion_factor", "Erosion"),
            ("deposition_factor", "Deposition"),
            ("capacity", "Capacity"),
        ):
            column.prop(owner, name, text=text)
    if "water" in sections:
        draw_water_level(layout, owner)
    if "flow" in sections:
        column = layout.column(align=True)
        column.prop(owner, "flow_source")
        if owner.flow_source == "SKETCH":
            for name in ("flow_width", "flow_speed", "flow_vertical_width"):
                column.prop(owner, name)
        elif owner.flow_source == "VDB":
            for name in ("vdb_path", "vdb_grid", "vdb_medium"):
                column.prop(owner, name)
    if "result" in sections:
        column = layout.column(align=True)
        column.prop(owner, "terrain")
        row = column.row()
        row.active = owner.terrain != "MESH"
        row.prop(owner, "resolution")
        column.prop(owner, "result_mode")
        column.prop(owner, "show_trajectories")
        row = column.row()
        row.active = owner.show_trajectories
        row.prop(owner, "trajectory_count")
    if "advanced" in sections:
        layout.column().prop(owner, "overrides")


def draw_water_level(layout, owner):
    """The island's water level, or the value of *owner* when that is off (erosion, ecosystem)."""
    column = layout.column(align=True)
    column.prop(owner, "use_island_water_level")
    row = column.row()
    row.active = not owner.use_island_water_level
    row.prop(owner, "water_level")


def draw_ecosystem_parameters(layout, owner):
    """Lay out the ecosystem parameters of *owner* (scene settings or the Grow Ecosystem operator)."""
    column = layout.column(align=True)
    column.prop(owner, "definitions_source")
    if owner.definitions_source == "FILE":
        column.prop(owner, "definitions_path")
    column = layout.column(align=True)
    for name in ("iterations", "spawns_per_type", "iteration_time", "seed"):
        column.prop(owner, name)
    column.prop(owner, "continue_run")
    draw_water_level(layout, owner)
    layout.column().prop(owner, "resolution")
    column = layout.column(align=True)
    column.prop(owner, "use_current_strokes")
    row = column.row(align=True)
    row.active = owner.use_current_strokes
    row.prop(owner, "current_speed", text="Speed")
    row = column.row(align=True)
    row.active = owner.use_current_strokes
    row.prop(owner, "current_sigma", text="Width σ")
    column = layout.column(align=True)
    column.prop(owner, "use_fitness_mask")
    column.prop(owner, "show_currents")


EVENT_ICONS = {"WATER_LEVEL": "MOD_OCEAN", "SUBSIDENCE": "MOD_DISPLACE", "STORM": "FORCE_WIND", "TEMPERATURE": "LIGHT_SUN"}
EVENT_FIELD_LABELS = {
    "amount": {"WATER_LEVEL": "Change ΔL (m)", "SUBSIDENCE": "Change ΔH (m)", "TEMPERATURE": "Change ΔT (°C)"},
    "centre": "Centre",
    "sigma": "Width σ",
    "wind": "Wind (m/s)",
}
_UNITS = {"WATER_LEVEL": "m", "SUBSIDENCE": "m", "TEMPERATURE": "°C"}


def event_summary(event):
    """One line for an event of the list: its kind, its amount or wind, and when."""
    label = EVENT_LABELS.get(event.kind, event.kind)
    if "amount" in EVENT_FIELDS.get(event.kind, ()):
        label += f" {event.amount:+.3g} {_UNITS[event.kind]}"
    else:
        label += f" {(event.wind[0] ** 2 + event.wind[1] ** 2) ** 0.5:.3g} m/s"
    when = f"{event.start:g} s" if event.end == event.start else f"{event.start:g}–{event.end:g} s"
    return f"{label}, {when}"


class ATOLL_UL_ecosystem_events(bpy.types.UIList):
    """The geomorphic events of the ecosystem, one line each."""

    bl_idname = "ATOLL_UL_ecosystem_events"

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index=0):
        layout.label(text=event_summary(item), icon=EVENT_ICONS.get(item.kind, "TIME"))


def draw_ecosystem_events(layout, settings):
    """The list of geomorphic events of *settings* (``scene.atoll_ecosystem``) with its add and
    remove buttons, and the fields of the selected event that its kind uses."""
    if len(settings.events) == 0:
        row = layout.row()
        row.label(text="No geomorphic events", icon="INFO")
        row.operator("atoll.add_ecosystem_event", text="Add", icon="ADD")
        return
    row = layout.row()
    row.template_list(ATOLL_UL_ecosystem_events.bl_idname, "", settings, "events", settings, "active_event", rows=3)
    buttons = row.column(align=True)
    buttons.operator("atoll.add_ecosystem_event", text="", icon="ADD")
    buttons.operator("atoll.remove_ecosystem_event", text="", icon="REMOVE")
    if not 0 <= settings.active_event < len(settings.events):
        return
    event = settings.events[settings.active_event]
    column = layout.column(align=True)
    column.prop(event, "kind")
    column.prop(event, "start")
    column.prop(event, "end")
    for name in EVENT_FIELDS[event.kind]:
        text = EVENT_FIELD_LABELS[name]
        column.prop(event, name, text=text[event.kind] if isinstance(text, dict) else text)
    if event.end < event.start:
        warning = layout.row()
        warning.alert = True
        warning.label(text="End comes before Start", icon="ERROR")
