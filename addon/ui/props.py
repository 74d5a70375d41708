"""Island, erosion and ecosystem parameters: one definition each, shared by the Scene settings
(``scene.atoll``, ``scene.atoll_erosion``, ``scene.atoll_ecosystem``, shown in the sidebar) and
the operators (shown in the redo panel); the ecosystem's geomorphic events, a list, live in the
settings only.

Blender reads property defaults when the add-on registers, and registering loads no native
code: the defaults are written here, the default scene's values and the "rain" preset's, and
tests keep them equal to the engine's ``atoll.default_scene()`` and ``atoll.erosion_preset``.
"""

import bpy
import numpy as np
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from .. import ecosystem_build, engine, exaggeration
from ..ecosystem_inputs import EVENT_KINDS

# The values of the engine's default scene (``atoll.default_scene()``), with Blender's own 256² grid.
ISLAND_DEFAULTS = {
    "seed": 0,
    "resolution": 256,
    "size": 0.0,
    "water_level": 0.0,
    "subsidence": 0.3,
    "lagoon_depth": 6.0,
    "back_reef_depth": 3.0,
    "crest_depth": 0.5,
    "photic_depth": 30.0,
    "crest_start": 0.6,
    "smoothness": 0.5,
    "use_corals": True,
    "wind_strength": 180.0,
    "wind_width": 240.0,
    "resistance_island": 0.7,
    "resistance_beach": 0.2,
    "resistance_lagoon": 0.0,
    "resistance_reef": 0.3,
    "resistance_fore_reef": 0.6,
    "resistance_abyss": 1.0,
}

RESISTANCE_REGIONS = (
    ("island", "Island"),
    ("beach", "Beach"),
    ("lagoon", "Lagoon"),
    ("reef", "Reef"),
    ("fore_reef", "Fore Reef"),
    ("abyss", "Abyss"),
)


def scene_defaults(scene=None):
    """Flat parameter values read from a scene dict; with None, the engine's default
    scene (but Blender's own 256² grid); ISLAND_DEFAULTS without the engine."""
    values = dict(ISLAND_DEFAULTS)
    try:
        if scene is None:
            if not engine.available():
                return values
            # The grid of the engine's default scene is the CLI's (512²); Blender keeps its
            # own 256² default, which suits interactive use. A given scene file's grid counts.
            values.update(engine.get().sketch.scene_parameters(engine.load().default_scene(), grid=False))
        else:
            values.update(engine.get().sketch.scene_parameters(scene))
        values["resolution"] = int(max(16, min(4096, values["resolution"])))
    except (KeyError, TypeError, ValueError, IndexError, engine.EngineMissingError):
        return dict(ISLAND_DEFAULTS)
    return values


#: The engine's limits of a length and of a coordinate [m] (native/include/atoll/core/Limits.h).
MAX_LENGTH = 2.0e7
WORLD_EXTENT = 1.0e7
#: The reef's depths, which the engine requires within the photic depth (corals grow only there).
REEF_DEPTHS = ("crest_depth", "back_reef_depth", "lagoon_depth")
#: The engine's largest photic depth [m] (island.coral.photic_depth in [0, 1e4]).
MAX_PHOTIC_DEPTH = 1.0e4


_linking = []  # non-empty while one of the two callbacks below sets the other side


def _linked(set_values):
    """Runs *set_values* unless a linked update is already under way (the values it sets would call
    back the other callback halfway, with the depths not yet all moved)."""
    if _linking:
        return
    _linking.append(True)
    try:
        set_values()
    finally:
        _linking.pop()


def _deepen_photic_zone(self, context):
    """A reef depth set deeper than the photic zone takes the photic depth down with it."""
    deepest = max(getattr(self, name) for name in REEF_DEPTHS)
    if self.photic_depth < deepest:
        _linked(lambda: setattr(self, "photic_depth", deepest))


def _keep_reef_in_photic_zone(self, context):
    """A photic depth set shallower than a reef depth brings that depth up with it."""

    def raise_depths():
        for name in REEF_DEPTHS:
            if getattr(self, name) > self.photic_depth:
                setattr(self, name, self.photic_depth)

    _linked(raise_depths)


def _depth(name, description, default, options, update):
    return FloatProperty(
        name=name,
        description=description + " (metres below the water level)",
        default=default,
        min=0.0,
        max=MAX_PHOTIC_DEPTH,
        soft_max=200.0,
        subtype="DISTANCE",
        precision=2,
        options=options,
        update=update,
    )


def wind_strength_property(name, description, options=("ANIMATABLE",)):
    """A wind stroke's strength [m]: the sidebar's (every stroke without its own) or one stroke's."""
    return FloatProperty(
        name=name,
        description=description,
        default=ISLAND_DEFAULTS["wind_strength"],
        min=0.0,
        max=MAX_LENGTH,
        soft_max=500.0,
        subtype="DISTANCE",
        options=set(options),
    )


def wind_width_property(name, description, options=("ANIMATABLE",)):
    """A wind stroke's width σ [m]: the sidebar's or one stroke's."""
    return FloatProperty(
        name=name,
        description=description,
        default=ISLAND_DEFAULTS["wind_width"],
        min=1.0,  # the engine samples a stroke every width / 4: 0.01 m on a 4 km stroke is too fine
        max=MAX_LENGTH,
        soft_max=2000.0,
        subtype="DISTANCE",
        options=set(options),
    )


def island_parameters(for_operator=False):
    """Fresh ``{name: bpy.props definition}`` for every island parameter (the scene dict's knobs).

    *for_operator* adds SKIP_SAVE: the operator must not start from its last-used
    values but from the sidebar's (a redo still keeps the values being tweaked).
    """
    d = ISLAND_DEFAULTS
    options = {"SKIP_SAVE"} if for_operator else {"ANIMATABLE"}
    parameters = {
        "resolution": IntProperty(
            name="Resolution",
            description="Height-field samples along each side of the terrain",
            default=d["resolution"],
            min=16,
            max=4096,
            soft_max=2048,
            options=options,
        ),
        "size": FloatProperty(
            name="Size",
            description="Side of the square terrain (m); 0 fits the abyss ring with a margin",
            default=d["size"],
            min=0.0,
            max=MAX_LENGTH,
            subtype="DISTANCE",
            options=options,
        ),
        "water_level": FloatProperty(
            name="Water Level",
            description="Height of the sea surface (m)",
            default=d["water_level"],
            min=-WORLD_EXTENT,
            max=WORLD_EXTENT,
            subtype="DISTANCE",
            options=options,
        ),
        "subsidence": FloatProperty(
            name="Subsidence",
            description="Subsidence factor λ of the volcanic island, from 0 to 1",
            default=d["subsidence"],
            min=0.0,
            max=1.0,
            subtype="FACTOR",
            options=options,
        ),
        "use_corals": BoolProperty(
            name="Corals",
            description="Grow corals over the subsided island (off: the bare volcano)",
            default=d["use_corals"],
            options=options,
        ),
        # The reef's depths stay within the photic depth: moving one past it moves the other.
        "lagoon_depth": _depth(
            "Lagoon Depth", "Depth of the lagoon floor, within the photic depth", d["lagoon_depth"], options, _deepen_photic_zone
        ),
        "back_reef_depth": _depth(
            "Back Reef Depth",
            "Depth of the back reef, within the photic depth",
            d["back_reef_depth"],
            options,
            _deepen_photic_zone,
        ),
        "crest_depth": _depth(
            "Crest Depth", "Depth of the reef crest, within the photic depth", d["crest_depth"], options, _deepen_photic_zone
        ),
        "photic_depth": _depth(
            "Photic Depth",
            "Deepest water where corals grow; the reef's depths stay within it",
            d["photic_depth"],
            options,
            _keep_reef_in_photic_zone,
        ),
        # The engine's ranges: the crest starts strictly inside the reef band, and the blends have
        # a positive smoothness.
        "crest_start": FloatProperty(
            name="Crest Start",
            description="Fraction of the reef band where the crest begins, strictly between 0 and 1",
            default=d["crest_start"],
            min=0.01,
            max=0.99,
            subtype="FACTOR",
            options=options,
        ),
        "smoothness": FloatProperty(
            name="Smoothness (1/m)",
            description="Smoothness k of the coral blends, in 1/m, more than 0",
            default=d["smoothness"],
            min=0.001,
            max=1.0e6,
            soft_max=10.0,
            precision=3,
            options=options,
        ),
        "wind_strength": wind_strength_property("Wind Strength", "Displacement (m) of the terrain on every wind stroke", options),
        "wind_width": wind_width_property("Wind Width", "Width σ (m) of the band each wind stroke affects", options),
    }
    for key, label in RESISTANCE_REGIONS:
        parameters[f"resistance_{key}"] = FloatProperty(
            name=f"{label} Resistance",
            description=f"Resistance ρ of the {label.lower()} band to the wind deformation, "
            "from 0 (follows the wind) to 1 (not deformed)",
            default=d[f"resistance_{key}"],
            min=0.0,
            max=1.0,
            subtype="FACTOR",
            options=options,
        )
    parameters["seed"] = IntProperty(
        name="Seed", description="Seed of the engine's random processes", default=d["seed"], min=0, options=options
    )
    return parameters


PARAMETER_NAMES = tuple(island_parameters())


def _tidy(value):
    """Blender stores float properties in single precision: give back the shortest decimal
    that rounds to the same float32 (0.6, not 0.6000000238418579) for the scene dict."""
    if isinstance(value, float):
        return float(str(np.float32(value)))
    return value


def parameter_values(owner):
    """``{name: value}`` of every island parameter on *owner* (settings or operator)."""
    return {name: _tidy(getattr(owner, name)) for name in PARAMETER_NAMES}


class AtollSettings(bpy.types.PropertyGroup):
    """Sidebar island parameters (``scene.atoll``); Island from Sketch starts from them."""

    __annotations__ = {
        **island_parameters(),
        "last_stats": StringProperty(name="Last Result", description="Statistics of the last generated island", default=""),
        "vertical_exaggeration": FloatProperty(
            name="Vertical Exaggeration",
            description="Show every Atoll terrain, its water and its objects with heights scaled by this factor about "
            "the water level (a modifier: the meshes, Export and Erode keep the real heights)",
            default=1.0,
            min=0.1,
            max=exaggeration.MAX_FACTOR,
            soft_min=1.0,
            soft_max=10.0,
            update=lambda self, context: exaggeration.show(context.scene),
        ),
    }


# --------------------------------------------------------------------------------------
# Erosion parameters (scene.atoll_erosion and the Erode operator)
# --------------------------------------------------------------------------------------

DEFAULT_EROSION_PRESET = "rain"
# The built-in presets (presets/erosion/*.json) and the default preset's values, for the
# property definitions; the menu shows the engine's own presets once it is loaded.
PRESET_NAMES = ("coastal", "karst", "landslide", "meanders", "multi", "rain", "river", "tunnel", "underwater", "volcano", "wind")
PRESET_DEFAULTS = {
    "particles": 100,
    "iterations": 10,
    "particle_radius": 20.0,
    "particle_density": 1000.0,
    "restitution": 1.0,
    "erosion_factor": 0.25,
    "deposition_factor": 0.3,
    "capacity": 10.0,
}

FLOW_SOURCES = (
    ("PRESET", "Preset", "The air and water flow the preset defines"),
    ("NONE", "None", "Still air and still water"),
    (
        "SKETCH",
        "Sketch Layers",
        "The 'wind' (air) and 'currents' (water) strokes of the Atoll Sketch, as 3D polylines; "
        "a medium whose layer is missing or empty keeps the preset's flow",
    ),
    ("VDB", "VDB File", "A velocity grid from an OpenVDB file, for the air or the water"),
)
SOURCE_PLACES = (
    ("PRESET", "Preset", "Where the preset puts its source, scaled to the terrain"),
    ("CURSOR", "3D Cursor", "At the 3D cursor"),
    ("OBJECT", "Object", "At the origin of the Source Object (an Empty, say)"),
)
RESULT_MODES = (
    ("REPLACE", "Replace", "Replace the mesh data of the selected object with the eroded terrain (undo restores it)"),
    ("NEW", "New Object", "Put the eroded terrain into a new object '<name> Eroded' (reused on the next run)"),
)


_PRESETS = {}


def erosion_presets():
    """``{name: preset dict}`` of the engine's erosion presets, once the engine is loaded ({} before,
    so that drawing the menu never loads it)."""
    if not _PRESETS and engine.loaded():
        atoll = engine.get()
        for name in atoll.EROSION_PRESETS:
            try:
                _PRESETS[name] = atoll.erosion_preset(name)
            except Exception:  # a preset this add-on cannot read stays out of the menu
                continue
    return _PRESETS


_ITEMS = []  # kept referenced: Blender does not copy the strings of dynamic enum items


def preset_items(self, context):
    """The preset menu: the engine's presets with their titles and descriptions, or the built-in
    names until the engine is loaded. An item's number is stable (its place in PRESET_NAMES)."""
    presets = erosion_presets()
    names = list(PRESET_NAMES) + [name for name in presets if name not in PRESET_NAMES]
    items = []
    for number, name in enumerate(names):
        preset = presets.get(name)
        if presets and preset is None:
            continue
        if preset is not None:
            items.append(
                (name, preset.get("title", name.title()), engine.get().erosion_spec.preset_tooltip(preset), "NONE", number)
            )
        else:
            note = "" if engine.available() else " (the Atoll engine is missing)"
            items.append((name, name.title(), f"Erosion preset{note}", "NONE", number))
    _ITEMS[:] = items
    return _ITEMS


def erosion_preset_values(name):
    """Flat parameter values (particles, iterations, particle_radius ...) of preset *name*."""
    try:
        atoll = engine.load()
        return {**PRESET_DEFAULTS, **atoll.erosion_spec.preset_values(atoll.erosion_preset(name))}
    except Exception:  # the engine is missing, or has no such preset
        return dict(PRESET_DEFAULTS)


# The parameters a preset sets (copied into the sidebar when its preset is chosen).
PRESET_PARAMETER_NAMES = (
    "particles",
    "iterations",
    "particle_radius",
    "particle_density",
    "restitution",
    "erosion_factor",
    "deposition_factor",
    "capacity",
)


def load_erosion_preset(owner, name=None):
    """Copy a preset's values (its particle counts and particle parameters) into *owner*."""
    values = erosion_preset_values(name or owner.preset)
    for key in PRESET_PARAMETER_NAMES:
        if key in values:
            setattr(owner, key, values[key])


def _preset_changed(self, context):
    load_erosion_preset(self)


def water_level_properties(options, meaning):
    """The island's water level or a value of one's own (erosion, ecosystem); *meaning* describes
    the value."""
    return {
        "use_island_water_level": BoolProperty(
            name="Island Water Level",
            description="Use the water level of the Atoll island (0 for other meshes) instead of the value below",
            default=True,
            options=options,
        ),
        "water_level": FloatProperty(name="Water Level", description=meaning, default=0.0, subtype="DISTANCE", options=options),
    }


def erosion_parameters(for_operator=False):
    """Fresh ``{name: bpy.props definition}`` for every erosion parameter.

    The sidebar's preset menu loads the preset's values into the other fields (an update
    callback); the operator has no such callback (keyword arguments would be overwritten
    in whatever order Blender sets them) and does the same in its execute instead.
    """
    d = PRESET_DEFAULTS
    options = {"SKIP_SAVE"} if for_operator else {"ANIMATABLE"}
    preset_kwargs = {} if for_operator else {"update": _preset_changed}
    return {
        "preset": EnumProperty(
            name="Preset",
            description="Erosion phenomenon (thesis Table 5.1): its terrain representation, "
            "emitter, flow and particle parameters",
            items=preset_items,
            default=PRESET_NAMES.index(DEFAULT_EROSION_PRESET),
            options=options,
            **preset_kwargs,
        ),
        "particles": IntProperty(
            name="Particles",
            description="Particles emitted per iteration (#P)",
            default=d["particles"],
            min=0,
            max=1000000,
            soft_min=1,
            soft_max=100000,
            options=options,
        ),
        "iterations": IntProperty(
            name="Iterations",
            description="Iterations (#N); the terrain changes after each",
            default=d["iterations"],
            min=0,
            max=10000,
            soft_min=1,
            soft_max=1000,
            options=options,
        ),
        "particle_radius": FloatProperty(
            name="Particle Radius",
            description="Radius R of the ball each particle erodes and deposits in (m)",
            default=d["particle_radius"],
            min=0.0,
            soft_max=200.0,
            subtype="DISTANCE",
            options=options,
        ),
        "particle_density": FloatProperty(
            name="Particle Density (kg/m³)",
            description="Density of a particle (kg/m³): water 1000; lighter than the " "medium floats, heavier sinks",
            default=d["particle_density"],
            min=0.0,
            soft_max=5000.0,
            options=options,
        ),
        "restitution": FloatProperty(
            name="Restitution",
            description="Coefficient of restitution on bounces, 0 (sticks) to 1 (elastic)",
            default=d["restitution"],
            min=0.0,
            max=1.0,
            subtype="FACTOR",
            options=options,
        ),
        "erosion_factor": FloatProperty(
            name="Erosion",
            description="Erosion factor K (eq. 5.4): how much matter a contact detaches",
            default=d["erosion_factor"],
            min=0.0,
            soft_max=20.0,
            options=options,
        ),
        "deposition_factor": FloatProperty(
            name="Deposition",
            description="Deposition factor ω (eq. 5.6): how fast carried matter settles",
            default=d["deposition_factor"],
            min=0.0,
            soft_max=20.0,
            options=options,
        ),
        "capacity": FloatProperty(
            name="Capacity",
            description="Most sediment a particle carries, in particle volumes",
            default=d["capacity"],
            min=0.0,
            soft_max=100.0,
            options=options,
        ),
        "scale_to_terrain": BoolProperty(
            name="Scale to Terrain",
            description="Scale the preset to the terrain: its particle radius, source positions, altitudes, water level "
            "(where the object has none) and voxel size follow the ratio of the terrain's extent to the preset's own "
            "terrain (cells × cell size); values you change are used as given",
            default=True,
            options=options,
        ),
        **water_level_properties(options, "Height of the water surface (m): water below, air above"),
        "flow_source": EnumProperty(
            name="Flow",
            description="Where the air and water velocities come from",
            items=FLOW_SOURCES,
            default="PRESET",
            options=options,
        ),
        "flow_width": FloatProperty(
            name="Stroke Width",
            description="Width σ of the flow around each sketched stroke (m)",
            default=100.0,
            min=0.0,
            soft_max=2000.0,
            subtype="DISTANCE",
            options=options,
        ),
        "flow_speed": FloatProperty(
            name="Stroke Speed",
            description="Flow speed on a sketched stroke, along its drawing direction (m/s)",
            default=5.0,
            unit="VELOCITY",
            soft_min=-50.0,
            soft_max=50.0,
            options=options,
        ),
        "flow_vertical_width": FloatProperty(
            name="Vertical Width",
            description="Vertical width of the flow around the strokes (m); 0: the width",
            default=0.0,
            min=0.0,
            soft_max=2000.0,
            subtype="DISTANCE",
            options=options,
        ),
        "vdb_path": StringProperty(
            name="VDB Flow File",
            description="OpenVDB file with a velocity (vector) grid in world coordinates",
            default="",
            subtype="FILE_PATH",
            options=options,
        ),
        "vdb_grid": StringProperty(
            name="Grid", description="Name of the velocity grid in the VDB file", default="vel", options=options
        ),
        "vdb_medium": EnumProperty(
            name="Medium",
            description="Which flow the VDB velocity replaces",
            items=(("WATER", "Water", "The water's flow"), ("AIR", "Air", "The air's flow")),
            default="WATER",
            options=options,
        ),
        "terrain": EnumProperty(
            name="Terrain",
            description="What the particles erode",
            items=(
                (
                    "PRESET",
                    "Preset's Representation",
                    "The mesh sampled into the representation the preset names (height field, voxels ...)",
                ),
                (
                    "MESH",
                    "Mesh Surface",
                    "The mesh itself: its vertices move in and out of the surface, its topology, UVs and materials "
                    "stay. A closed mesh needs outward normals, an open one must face up",
                ),
            ),
            default="PRESET",
            options=options,
        ),
        "resolution": IntProperty(
            name="Resolution",
            description="Samples along the longer side when a mesh is sampled from above; 0: an Atoll island's "
            "own grid (or any regular grid mesh's), 256 for other meshes",
            default=0,
            min=0,
            max=4096,
            soft_max=1024,
            options=options,
        ),
        "result_mode": EnumProperty(
            name="Result", description="Where the eroded terrain goes", items=RESULT_MODES, default="REPLACE", options=options
        ),
        "show_trajectories": BoolProperty(
            name="Show Trajectories",
            description="Record some particle paths and show them as a curve object",
            default=False,
            options=options,
        ),
        "trajectory_count": IntProperty(
            name="Paths per Iteration",
            description="Particle paths recorded per iteration",
            default=20,
            min=1,
            max=100000,
            soft_max=500,
            options=options,
        ),
        "seed": IntProperty(name="Seed", description="Seed of the erosion's random draws", default=0, min=0, options=options),
        "source_at": EnumProperty(
            name="Source",
            description="Where a preset with a source (river, tunnel, karst, meanders, volcano) releases its particles",
            items=SOURCE_PLACES,
            default="PRESET",
            options=options,
        ),
        "source_object": StringProperty(
            name="Source Object",
            description="The object (an Empty, say) whose origin is the source, for Source: Object",
            default="",
            options=options,
        ),
        "overrides": StringProperty(
            name="Overrides",
            description="Advanced: extra keys of the scene's erosion section as JSON, merged "
            'last, e.g. {"max_steps": 500, "terrain": {"cells": [64, 64, 20]}}',
            default="",
            options=options,
        ),
    }


EROSION_PARAMETER_NAMES = tuple(erosion_parameters())


def erosion_values(owner):
    """``{name: value}`` of every erosion parameter on *owner* (settings or operator)."""
    return {name: getattr(owner, name) for name in EROSION_PARAMETER_NAMES}


class AtollErosionSettings(bpy.types.PropertyGroup):
    """Sidebar erosion parameters (``scene.atoll_erosion``); Erode starts from them."""

    __annotations__ = {
        **erosion_parameters(),
        "last_balance": StringProperty(name="Last Erosion", description="Mass balance of the last erosion", default=""),
    }


# --------------------------------------------------------------------------------------
# Ecosystem parameters (scene.atoll_ecosystem and the Grow Ecosystem operator)
# --------------------------------------------------------------------------------------

# The defaults of the scene's ecosystem section (docs/scene-file.md), but for one run in the
# sidebar: a few iterations with a few spawns each; the current strokes' speed and σ are the
# section's own defaults.
ECOSYSTEM_DEFAULTS = {"iterations": 10, "spawns_per_type": 1, "iteration_time": 1.0, "current_speed": 1.0, "current_sigma": 10.0}

DEFINITIONS_SOURCES = (
    ("BUILTIN", "Built-in", "The materials and object types of the thesis' reef island, canyon and coral scenes"),
    ("FILE", "File", "A definitions JSON file (docs/ecosystem-definitions.md)"),
)


def ecosystem_parameters(for_operator=False):
    """Fresh ``{name: bpy.props definition}`` for every ecosystem parameter (the ecosystem
    section's knobs); *for_operator* adds SKIP_SAVE as for the other operators."""
    d = ECOSYSTEM_DEFAULTS
    options = {"SKIP_SAVE"} if for_operator else {"ANIMATABLE"}
    return {
        "definitions_source": EnumProperty(
            name="Definitions",
            description="Which materials and object types grow",
            items=DEFINITIONS_SOURCES,
            default="BUILTIN",
            options=options,
        ),
        "definitions_path": StringProperty(
            name="Definitions File",
            description="Definitions JSON file: materials and object types with their fitness expressions",
            default="",
            subtype="FILE_PATH",
            options=options,
        ),
        "iterations": IntProperty(
            name="Iterations",
            description="Iterations of the loop: objects spawn, fit, change the environment and die in each",
            default=d["iterations"],
            min=0,
            max=10000,
            soft_max=200,
            options=options,
        ),
        "spawns_per_type": IntProperty(
            name="Spawns per Type",
            description="Most new objects of each type per iteration",
            default=d["spawns_per_type"],
            min=0,
            max=1000,
            soft_max=50,
            options=options,
        ),
        "iteration_time": FloatProperty(
            name="Iteration Time",
            description="Simulated time of one iteration (s): ages, growth and events advance by it",
            default=d["iteration_time"],
            subtype="TIME_ABSOLUTE",
            min=1e-6,
            soft_max=1000.0,
            options=options,
        ),
        "continue_run": BoolProperty(
            name="Continue",
            description="Go on from the objects of the previous run on this terrain (the 'Atoll Ecosystem' collection) "
            "as they are now, moved, deleted or reshaped, with their ages, and from the time that run ended; "
            "off: start from an empty terrain at time 0",
            default=True,
            options=options,
        ),
        **water_level_properties(options, "Height of the water surface (m): depth is measured from it"),
        "resolution": IntProperty(
            name="Resolution",
            description="Samples along the longer side when a mesh is sampled from above; 0: an Atoll island's "
            "own grid (or any regular grid mesh's), 256 for other meshes",
            default=0,
            min=0,
            max=4096,
            soft_max=1024,
            options=options,
        ),
        "use_current_strokes": BoolProperty(
            name="Current Strokes",
            description="The strokes of the Atoll Sketch's 'currents' layer are currents the artist draws (W_user), "
            "in the direction they were drawn",
            default=True,
            options=options,
        ),
        "current_speed": FloatProperty(
            name="Stroke Speed",
            description="Speed of the water on a current stroke (m/s), along its drawing direction",
            default=d["current_speed"],
            unit="VELOCITY",
            soft_min=-10.0,
            soft_max=10.0,
            options=options,
        ),
        "current_sigma": FloatProperty(
            name="Stroke Width σ",
            description="Width σ of the band of water each current stroke moves (m)",
            default=d["current_sigma"],
            min=1e-3,
            soft_max=1000.0,
            subtype="DISTANCE",
            options=options,
        ),
        "use_fitness_mask": BoolProperty(
            name="Fitness Mask",
            description="Multiply every fitness for spawning by the terrain's 'eco_mask' vertex attribute "
            "(0: nothing spawns, 1: as it is) when the terrain has one",
            default=True,
            options=options,
        ),
        "show_currents": BoolProperty(
            name="Current Arrows",
            description="Show the run's currents as the arrows of an object 'Eco Currents' in the collection",
            default=True,
            options=options,
        ),
        "seed": IntProperty(
            name="Seed", description="Seed of the expressions' noise and random", default=0, min=0, options=options
        ),
    }


ECOSYSTEM_PARAMETER_NAMES = tuple(ecosystem_parameters())


def ecosystem_values(owner):
    """``{name: value}`` of every ecosystem parameter on *owner* (settings or operator)."""
    return {name: _tidy(getattr(owner, name)) for name in ECOSYSTEM_PARAMETER_NAMES}


class AtollEcosystemEvent(bpy.types.PropertyGroup):
    """One geomorphic event of the ecosystem (``scene.atoll_ecosystem.events``); only the fields its
    kind uses are written into the section."""

    __annotations__ = {
        "kind": EnumProperty(
            name="Kind",
            description="What the event changes",
            items=[(kind, label, description) for kind, label, description, _ in EVENT_KINDS],
            default="WATER_LEVEL",
        ),
        "start": FloatProperty(
            name="Start",
            description="Simulated time the event begins (s)",
            default=0.0,
            min=0.0,
            soft_max=1000.0,
            subtype="TIME_ABSOLUTE",
        ),
        "end": FloatProperty(
            name="End",
            description="Simulated time the event is complete (s); the same as the start: a sudden change",
            default=0.0,
            subtype="TIME_ABSOLUTE",
            min=0.0,
            soft_max=1000.0,
        ),
        "amount": FloatProperty(
            name="Amount",
            description="How much the event changes: the water level or the ground (m), the temperature (°C)",
            default=-2.0,
            soft_min=-100.0,
            soft_max=100.0,
        ),
        "centre": FloatVectorProperty(
            name="Centre", description="World X and Y of the event's centre (m)", size=2, default=(0.0, 0.0), subtype="XYZ_LENGTH"
        ),
        "sigma": FloatProperty(
            name="Width σ",
            description="Width σ of the event's footprint around its centre (m)",
            default=100.0,
            min=1e-3,
            soft_max=10000.0,
            subtype="DISTANCE",
        ),
        "wind": FloatVectorProperty(
            name="Wind",
            description="The storm's current at its centre, X and Y (m/s)",
            size=2,
            default=(0.0, 2.0),
            unit="VELOCITY",
        ),
    }


def event_values(settings):
    """The events of *settings* (``scene.atoll_ecosystem``) as plain dicts, in list order:
    ``{"kind", "start", "end", "amount", "centre", "sigma", "wind"}`` (every field; which ones a kind
    uses is ``ecosystem_inputs.EVENT_FIELDS``)."""
    if settings is None:
        return []
    return [
        {
            "kind": event.kind,
            "start": _tidy(event.start),
            "end": _tidy(event.end),
            "amount": _tidy(event.amount),
            "centre": [_tidy(v) for v in event.centre],
            "sigma": _tidy(event.sigma),
            "wind": [_tidy(v) for v in event.wind],
        }
        for event in settings.events
    ]


def _show_materials_changed(self, context):
    ecosystem_build.show_materials(context, self.show_materials)


class AtollEcosystemSettings(bpy.types.PropertyGroup):
    """Sidebar ecosystem parameters (``scene.atoll_ecosystem``); Grow Ecosystem starts from them."""

    __annotations__ = {
        **ecosystem_parameters(),
        "events": CollectionProperty(type=AtollEcosystemEvent, name="Events", description="Geomorphic events of the run"),
        "active_event": IntProperty(name="Active Event", default=0, min=0),
        "show_materials": BoolProperty(
            name="Show Materials",
            description="Show the ecosystem's materials (sand, limestone, polyps ...) on the terrain with the "
            "material 'Atoll Ecosystem Materials'; off: the terrain's own material again",
            default=False,
            update=_show_materials_changed,
        ),
        "last_summary": StringProperty(name="Last Ecosystem", description="What the last run grew", default=""),
    }


CLASSES = [AtollSettings, AtollErosionSettings, AtollEcosystemEvent, AtollEcosystemSettings]


def register_scene_properties():
    bpy.types.Scene.atoll = PointerProperty(type=AtollSettings)
    bpy.types.Scene.atoll_erosion = PointerProperty(type=AtollErosionSettings)
    bpy.types.Scene.atoll_ecosystem = PointerProperty(type=AtollEcosystemSettings)


def unregister_scene_properties():
    if hasattr(bpy.types.Scene, "atoll_ecosystem"):
        del bpy.types.Scene.atoll_ecosystem
    if hasattr(bpy.types.Scene, "atoll_erosion"):
        del bpy.types.Scene.atoll_erosion
    if hasattr(bpy.types.Scene, "atoll"):
        del bpy.types.Scene.atoll
