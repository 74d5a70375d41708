"""How the parameters are laid out, in the sidebar panels and in the operators' redo panels."""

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
    draw_water_level(layout, owner)
    layout.column().prop(owner, "resolution")
