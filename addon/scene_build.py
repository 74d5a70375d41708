"""Engine results -> Blender objects.

The engine lays an island out for display (``atoll.island_surface``, checked, no bpy);
``build()`` writes it into bpy.data: the "Atoll Island" mesh object with POINT attributes
``height``, ``region``, ``coral``, ``xtilde``, its Cycles material (colours along ``xtilde``),
and the "Atoll Water" plane at the water level (a Solidify modifier makes it a slab down to
below the deepest ground, for the water's absorbing volume), all in the "Atoll" collection.
Re-running reuses the objects (the ones the sketch made last, even renamed), swaps in new
meshes, removes the old ones if orphaned, and keeps the artist's names, modifiers and materials.
"""

import hashlib
import json

import bpy
import numpy as np

COLLECTION_NAME = "Atoll"
ISLAND_NAME = "Atoll Island"
WATER_NAME = "Atoll Water"
ISLAND_MATERIAL_NAME = "Atoll Island"
WATER_MATERIAL_NAME = "Atoll Water"
SCENE_PROPERTY = "atoll_scene"


def attribute_type(values):
    """Blender's attribute data type for per-vertex values: 'INT' for integers, else 'FLOAT'."""
    return "INT" if np.issubdtype(np.asarray(values).dtype, np.integer) else "FLOAT"


# --------------------------------------------------------------------------------------
# Meshes
# --------------------------------------------------------------------------------------


def _mesh_from_arrays(name, coordinates, loop_vertices, loop_starts):
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(coordinates) // 3)
    # Writing the attributes directly is ~20x faster than vertices/loops.foreach_set.
    mesh.attributes["position"].data.foreach_set("vector", coordinates)
    mesh.loops.add(len(loop_vertices))
    corner_vert = mesh.attributes.get(".corner_vert")  # storage of loop.vertex_index since 4.0
    if corner_vert is not None and corner_vert.data_type == "INT" and corner_vert.domain == "CORNER":
        corner_vert.data.foreach_set("value", loop_vertices)
    else:
        mesh.loops.foreach_set("vertex_index", loop_vertices)
    mesh.polygons.add(len(loop_starts))
    mesh.polygons.foreach_set("loop_start", loop_starts)
    mesh.update(calc_edges=True)
    return mesh


def _island_mesh(surface):
    quads = surface.quads
    mesh = _mesh_from_arrays(ISLAND_NAME, surface.vertices.ravel(), quads.ravel(), np.arange(0, quads.size, 4, dtype=np.int32))
    for name, values in surface.attributes.items():
        mesh.attributes.new(name, attribute_type(values), "POINT").data.foreach_set("value", values)
    mesh.shade_smooth()
    return mesh


def _water_mesh(surface):
    return _mesh_from_arrays(WATER_NAME, surface.water_corners.ravel(), np.arange(4, dtype=np.int32), np.zeros(1, dtype=np.int32))


def ensure_collection(scene):
    """The "Atoll" collection, created and linked into *scene* if needed."""
    collection = bpy.data.collections.get(COLLECTION_NAME)
    if collection is None:
        collection = bpy.data.collections.new(COLLECTION_NAME)
    if collection not in scene.collection.children_recursive:
        scene.collection.children.link(collection)
    return collection


def target_object(name, known=None):
    """The object a re-run updates: *known* (the one the sketch made last, whatever the artist
    renamed it to) while it is a mesh in the file, else the mesh object called *name*, else None."""
    if known is not None and known.name in bpy.data.objects and known.type == "MESH":
        return known
    obj = bpy.data.objects.get(name)
    return obj if obj is not None and obj.type == "MESH" else None


def _put_mesh(scene, collection, name, mesh, obj=None):
    """Give *obj* (or a new object *name*) the new *mesh*; drop the old mesh if orphaned. The
    object keeps its name, transform, modifiers and object-level materials."""
    if obj is None:
        blocking = bpy.data.objects.get(name)
        if blocking is not None:  # another kind of object holds the name
            blocking.name = name + " (old)"
        obj = bpy.data.objects.new(name, mesh)
    else:
        old = obj.data
        obj.data = mesh
        if old is not None and old.users == 0:
            bpy.data.meshes.remove(old)
    mesh.name = obj.name
    if scene.objects.get(obj.name) is None and collection.objects.get(obj.name) is None:
        collection.objects.link(obj)
    return obj


def _materials_for(obj, atoll_material):
    """The material list of *obj*'s next mesh: its present mesh's (an artist's own materials stay,
    the Atoll material among them is the refreshed one), or the Atoll material for a new object."""
    old = list(obj.data.materials) if obj is not None and obj.data is not None else []
    if not old:
        return [atoll_material]
    return [atoll_material if m is not None and m.name == atoll_material.name else m for m in old]


# --------------------------------------------------------------------------------------
# Materials
# --------------------------------------------------------------------------------------


def _socket(sockets, identifier):
    for socket in sockets:
        if socket.identifier == identifier:
            return socket
    raise KeyError(identifier)


def _set_input(node, name, value):
    socket = node.inputs.get(name)
    if socket is not None:
        socket.default_value = value


def _fresh_node_tree(name):
    material = bpy.data.materials.get(name)
    if material is None:
        material = bpy.data.materials.new(name)
    if material.node_tree is None:
        material.use_nodes = True  # Blender 4.x; 5.0 materials always have a node tree
    tree = material.node_tree
    tree.nodes.clear()
    return material, tree


WATER_SURFACE_PROPERTY = "atoll_water_surface"  # on the water object: its level [m]
SIGNATURE_PROPERTY = "atoll_signature"  # the node tree's signature when Atoll built it


def _value(v):
    if isinstance(v, float):
        return round(v, 6)
    if hasattr(v, "__len__") and not isinstance(v, str):
        return [_value(x) for x in v]
    return v if isinstance(v, (int, str, bool)) or v is None else str(v)


def node_signature(tree):
    """A digest of a node tree: its nodes (type, name, settings, unlinked input values, colour ramp
    stops) and links. It changes when an artist edits the material, not when Blender redraws it."""
    nodes = []
    for node in sorted(tree.nodes, key=lambda n: n.name):
        entry = [node.bl_idname, node.name, node.label]
        for attribute in (
            "operation",
            "blend_type",
            "data_type",
            "attribute_name",
            "attribute_type",
            "interpolation_type",
            "clamp",
        ):
            if hasattr(node, attribute):
                entry.append([attribute, _value(getattr(node, attribute))])
        for socket in node.inputs:
            if not socket.is_linked and hasattr(socket, "default_value"):
                entry.append([socket.identifier, _value(socket.default_value)])
        ramp = getattr(node, "color_ramp", None)
        if ramp is not None:
            entry.append([[_value(e.position), _value(e.color)] for e in ramp.elements])
        nodes.append(entry)
    links = sorted(
        [link.from_node.name, link.from_socket.identifier, link.to_node.name, link.to_socket.identifier] for link in tree.links
    )
    return hashlib.sha256(json.dumps([nodes, links]).encode()).hexdigest()


def stamp_material(material):
    """Records that Atoll made *material*'s node tree as it is now."""
    material[SIGNATURE_PROPERTY] = node_signature(material.node_tree)


def edited_by_artist(name):
    """The material *name* exists with a node tree changed since Atoll built it: Atoll keeps it."""
    material = bpy.data.materials.get(name)
    if material is None or material.node_tree is None or SIGNATURE_PROPERTY not in material:
        return None
    return material if node_signature(material.node_tree) != material[SIGNATURE_PROPERTY] else None


def _attribute_node(tree, name, location):
    node = tree.nodes.new("ShaderNodeAttribute")
    node.attribute_type = "GEOMETRY"
    node.attribute_name = name
    node.label = f"Attribute '{name}'"
    node.location = location
    return node


def _math(tree, operation, location, a=None, b=None):
    node = tree.nodes.new("ShaderNodeMath")
    node.operation = operation
    node.location = location
    for index, value in ((0, a), (1, b)):
        if isinstance(value, (int, float)):
            node.inputs[index].default_value = value
        elif value is not None:
            tree.links.new(value, node.inputs[index])
    return node


# The island colours follow x̃ (eq. 2.1), which is continuous, rather than the integer
# ``region`` label, which would show the grid's stair-steps at every band edge. Each band
# of x̃ holds its region's colour and blends linearly into the next over 2 * BAND_BLEND.
XTILDE_RAMP_MAX = 6.0  # the ramp reads x̃ / XTILDE_RAMP_MAX; the abyss colour holds from 5 on
BAND_BLEND = 0.04  # half-width (in x̃) of the blend at each band edge
ROCK_COLOUR = (0.24, 0.21, 0.17)  # bare rock on the island's steep or high ground
VEGETATION_DEEP = (0.06, 0.14, 0.03)  # dense forest, mixed into the island green in patches
CORAL_COLOUR = (0.95, 0.52, 0.50)  # live coral where it is thick in the photic zone
SAND_NOISE_SCALE = 1.0 / 90.0  # 1/m: patches of vegetation, sand ripples, coral heads
CORAL_NOISE_SCALE = 1.0 / 60.0

# Water: a clear, slightly blue-green absorbing column (coefficients per metre of path).
# The surface is a plane at the water level; a Solidify modifier gives it a bottom face
# below the deepest ground, so that the volume lies between the surface and the seabed.
WATER_ABSORPTION = (0.10, 0.025, 0.017)  # 1/m (red, green, blue)
WATER_DEEP_COLOUR = (0.008, 0.05, 0.16)  # radiance of a very deep column (in-scattering, faked)
WATER_SLAB_MODIFIER = "Atoll Water Depth"


def band_stops(crest_start=0.6):
    """The bands of x̃ as ``[(region, x̃ from, x̃ to), ...]`` (docs/regions.md)."""
    crest = 3.0 + min(max(float(crest_start), 0.0), 1.0)
    return [
        ("island", 0.0, 1.0),
        ("beach", 1.0, 2.0),
        ("lagoon", 2.0, 3.0),
        ("back_reef", 3.0, crest),
        ("reef_crest", crest, 4.0),
        ("fore_reef", 4.0, 5.0),
        ("abyss", 5.0, XTILDE_RAMP_MAX),
    ]


def _ramp_stops(region_colours, crest_start):
    """Colour-ramp stops ``[(position, colour), ...]``: each band holds its colour up to
    BAND_BLEND from its edges; an empty band (crest_start 0 or 1) has no stops."""
    stops = []
    bands = band_stops(crest_start)
    for index, (name, low, high) in enumerate(bands):
        if high - low <= 1e-6:
            continue
        blend = min(BAND_BLEND, (high - low) / 4.0)
        start = low if index == 0 else low + blend
        end = high if index == len(bands) - 1 else high - blend
        colour = (*region_colours[name][:3], 1.0)
        stops += [(start / XTILDE_RAMP_MAX, colour), (end / XTILDE_RAMP_MAX, colour)]
    return stops


def _colour_ramp(tree, location, stops, label):
    ramp = tree.nodes.new("ShaderNodeValToRGB")
    ramp.label = label
    ramp.location = location
    ramp.color_ramp.interpolation = "LINEAR"
    elements = ramp.color_ramp.elements
    while len(elements) < len(stops):
        elements.new(1.0)
    # ascending assignments keep the elements in order (Blender re-sorts on every change)
    for element, (position, _) in zip(elements, stops, strict=False):
        element.position = position
    for element, (_, colour) in zip(elements, stops, strict=False):
        element.color = colour
    return ramp


def _noise(tree, location, coordinates, scale, detail=3.0, label=""):
    node = tree.nodes.new("ShaderNodeTexNoise")
    node.location = location
    node.label = label
    if hasattr(node, "noise_dimensions"):
        node.noise_dimensions = "3D"
    tree.links.new(coordinates, node.inputs["Vector"])
    _set_input(node, "Scale", scale)
    _set_input(node, "Detail", detail)
    _set_input(node, "Roughness", 0.55)
    return node


def _mix(tree, location, label, factor, a, b):
    """Colour mix node: *factor*, *a*, *b* are sockets or constants."""
    node = _mix_colour(tree, location, label)
    for identifier, value in (("Factor_Float", factor), ("A_Color", a), ("B_Color", b)):
        socket = _socket(node.inputs, identifier)
        if isinstance(value, bpy.types.NodeSocket):
            tree.links.new(value, socket)
        elif isinstance(value, (int, float)):
            socket.default_value = value
        else:
            socket.default_value = (*value[:3], 1.0)
    return _socket(node.outputs, "Result_Color")


def _ranged(tree, location, value, from_min, from_max, to_min=0.0, to_max=1.0, label="", smooth=False):
    node = _map_range(tree, location, from_min, from_max, to_min, to_max, label=label)
    if smooth:
        node.interpolation_type = "SMOOTHSTEP"
    tree.links.new(value, node.inputs["Value"])
    return node.outputs["Result"]


def build_island_material(region_names, region_colours, water_level, photic_depth, crest_start=0.6, peak=None):
    """The Cycles material "Atoll Island", rebuilt from scratch (deterministic).

    * Base colour: the region colours (``atoll.REGION_COLOURS``) along x̃ (``xtilde``
      attribute) through a LINEAR colour ramp, so band edges are smooth contours, not the
      grid's stair-steps (the ``region`` attribute stays on the mesh as the label).
    * Island: rock on steep slopes and near the summit (*peak*, the highest ``height``),
      vegetation of varying green elsewhere.
    * ``coral``: thick coral turns brighter and pinker, in patches, fading out towards
      half the photic depth.
    * ``height``: ground below the water level darkens towards the deep-sea colour, fully at
      the photic depth (the water volume adds the colour of the water column on top).
    """
    missing = [name for name, _, _ in band_stops(crest_start) if name not in region_colours]
    if missing:
        raise ValueError(f"no colour for the regions {missing} (have {list(region_names)})")
    material, tree = _fresh_node_tree(ISLAND_MATERIAL_NAME)
    links = tree.links
    photic_depth = max(float(photic_depth), 1e-3)

    output = tree.nodes.new("ShaderNodeOutputMaterial")
    output.location = (1500, 0)
    bsdf = tree.nodes.new("ShaderNodeBsdfPrincipled")
    bsdf.location = (1200, 0)
    links.new(bsdf.outputs["BSDF"], output.inputs["Surface"])
    _set_input(bsdf, "Roughness", 0.85)

    # x̃ -> band colour
    xtilde = _attribute_node(tree, "xtilde", (-1200, 400)).outputs["Fac"]
    fac = _math(tree, "DIVIDE", (-1000, 400), xtilde, XTILDE_RAMP_MAX)
    ramp = _colour_ramp(tree, (-800, 400), _ramp_stops(region_colours, crest_start), "Band colours")
    links.new(fac.outputs["Value"], ramp.inputs["Fac"])

    # texture: low-frequency patches (object space, so they stay put when the object moves)
    coordinates = tree.nodes.new("ShaderNodeTexCoord")
    coordinates.location = (-1400, 0)
    patches = _noise(tree, (-1200, 100), coordinates.outputs["Object"], SAND_NOISE_SCALE, 1.5, "Patches")
    variation = _ranged(tree, (-1000, 100), patches.outputs["Fac"], 0.3, 0.7, 0.84, 1.06, "Variation")
    varied = tree.nodes.new("ShaderNodeVectorMath")
    varied.operation = "SCALE"
    varied.label = "Varied colour"
    varied.location = (-500, 300)
    links.new(ramp.outputs["Color"], varied.inputs[0])
    links.new(variation, varied.inputs["Scale"])
    colour = varied.outputs["Vector"]

    # island: deeper greens in patches, rock on steep slopes (object-space normal, so a
    # display-only Z scale does not change it) and near the summit
    land = _ranged(tree, (-1000, -100), xtilde, 0.92, 1.0, 1.0, 0.0, "On the island")
    forest = _ranged(tree, (-1000, -250), patches.outputs["Fac"], 0.3, 0.6, 0.75, 0.1, "Forest patches")
    dense = _math(tree, "MULTIPLY", (-800, -200), land, forest)
    colour = _mix(tree, (-300, 300), "Vegetation", dense.outputs["Value"], colour, VEGETATION_DEEP)
    normal_z = tree.nodes.new("ShaderNodeSeparateXYZ")
    normal_z.location = (-1200, -400)
    links.new(coordinates.outputs["Normal"], normal_z.inputs["Vector"])
    steep = _ranged(tree, (-1000, -400), normal_z.outputs["Z"], 0.8, 0.5, label="Steep", smooth=True)
    steep = _math(
        tree,
        "MULTIPLY",
        (-900, -450),
        steep,
        _ranged(tree, (-1100, -550), patches.outputs["Fac"], 0.35, 0.6, 0.3, 1.0, "Rock patches"),
    ).outputs["Value"]
    height = _attribute_node(tree, "height", (-1400, -700)).outputs["Fac"]
    top = float(peak) if peak is not None and peak > water_level else water_level + 1.0
    high = _ranged(
        tree,
        (-1000, -600),
        height,
        water_level + 0.8 * (top - water_level),
        water_level + 1.0 * (top - water_level),
        label="High ground",
        smooth=True,
    )
    rocky = _math(tree, "MAXIMUM", (-800, -450), steep, high)
    rock = _math(tree, "MULTIPLY", (-600, -300), rocky.outputs["Value"], land)
    colour = _mix(tree, (-100, 300), "Rock", rock.outputs["Value"], colour, ROCK_COLOUR)

    # depth below the water level (negative on land)
    level = tree.nodes.new("ShaderNodeValue")
    level.label = level.name = "Water Level"
    level.location = (-1400, -900)
    level.outputs[0].default_value = water_level
    depth = _math(tree, "SUBTRACT", (-1200, -900), level.outputs[0], height).outputs["Value"]

    # live coral: thick coral within the photic zone, in patches, brighter and pinker
    coral = _attribute_node(tree, "coral", (-1400, -1100)).outputs["Fac"]
    thick = _ranged(tree, (-1000, -1100), coral, 0.0, 2.5, 0.0, 0.7, "Coral amount")
    photic = _ranged(tree, (-1000, -1300), depth, 0.0, 0.5 * photic_depth, 1.0, 0.0, "Photic zone", smooth=True)
    heads = _noise(tree, (-1000, -1500), coordinates.outputs["Object"], CORAL_NOISE_SCALE, 1.0, "Coral heads")
    patchy = _ranged(tree, (-800, -1500), heads.outputs["Fac"], 0.4, 0.62, 0.35, 1.0, "Coral patches")
    live = _math(tree, "MULTIPLY", (-800, -1200), thick, photic)
    live = _math(tree, "MULTIPLY", (-600, -1200), live.outputs["Value"], patchy)
    colour = _mix(tree, (100, 300), "Live coral", live.outputs["Value"], colour, CORAL_COLOUR)

    # deeper ground fades towards the deep-sea colour
    fade = _ranged(tree, (-600, -900), depth, 0.0, photic_depth, label="Depth fade", smooth=True)
    abyss = region_colours.get("abyss", (0.04, 0.10, 0.25))
    colour = _mix(tree, (300, 300), "Deep water", fade, colour, [0.6 * c for c in abyss[:3]])
    links.new(colour, bsdf.inputs["Base Color"])
    stamp_material(material)
    return material


def _map_range(tree, location, from_min, from_max, to_min, to_max, label=""):
    node = tree.nodes.new("ShaderNodeMapRange")
    node.location = location
    node.label = label
    node.clamp = True
    for name, value in (("From Min", from_min), ("From Max", from_max), ("To Min", to_min), ("To Max", to_max)):
        _set_input(node, name, value)
    return node


def _mix_colour(tree, location, label):
    node = tree.nodes.new("ShaderNodeMix")
    node.data_type = "RGBA"
    node.location = location
    node.label = label
    return node


def water_volume_settings(vertical_scale=1.0):
    """Volume Absorption colour/density and Emission colour/strength of the water column.

    Absorption is ``density * (1 - colour)`` per metre (WATER_ABSORPTION); the emission is
    a cheap stand-in for light scattered in the water, chosen so that a very deep column
    tends to WATER_DEEP_COLOUR (radiance emission / absorption). *vertical_scale* is the
    display-only Z scale of the objects: depths look that much deeper, so the coefficients
    are divided by it to keep the water looking as deep as the data says.
    """
    scale = max(float(vertical_scale), 1e-6)
    sigma = [a / scale for a in WATER_ABSORPTION]
    density = max(sigma)
    absorption_colour = tuple(1.0 - s / density for s in sigma)
    glow = [s * c for s, c in zip(sigma, WATER_DEEP_COLOUR, strict=False)]
    strength = max(glow)
    glow_colour = tuple(g / strength for g in glow) if strength > 0 else (0.0, 0.0, 0.0)
    return {"absorption_colour": absorption_colour, "density": density, "glow_colour": glow_colour, "glow_strength": strength}


def set_water_vertical_scale(material, vertical_scale):
    """Adapt the water column of *material* ("Atoll Water") to a display Z scale."""
    settings = water_volume_settings(vertical_scale)
    nodes = material.node_tree.nodes
    absorption, glow = nodes["Water Absorption"], nodes["Water Glow"]
    absorption.inputs["Color"].default_value = (*settings["absorption_colour"], 1.0)
    absorption.inputs["Density"].default_value = settings["density"]
    glow.inputs["Color"].default_value = (*settings["glow_colour"], 1.0)
    glow.inputs["Strength"].default_value = settings["glow_strength"]


def build_water_material(vertical_scale=1.0, water_level=0.0, thickness=1.0):
    """The Cycles material "Atoll Water": a clear refractive surface over an absorbing column.

    Surface: Principled BSDF, transmission 1, IOR 1.33, roughness 0.02, white (the colour
    comes from the volume). Shadow rays see the surface as fully transparent, so sun and
    sky reach the seabed through the water column (Cycles renders no refractive caustics
    here) and are absorbed on the way down. The slab's bottom (object-space height below
    *water_level* - 1 % of *thickness*) is opaque black. Volume: Volume Absorption plus a
    faint Emission (see ``water_volume_settings``); it needs the slab that ``build()``
    makes with a Solidify modifier.
    """
    material, tree = _fresh_node_tree(WATER_MATERIAL_NAME)
    links = tree.links
    output = tree.nodes.new("ShaderNodeOutputMaterial")
    output.location = (600, 0)
    bsdf = tree.nodes.new("ShaderNodeBsdfPrincipled")
    bsdf.location = (0, 200)
    _set_input(bsdf, "Base Color", (1.0, 1.0, 1.0, 1.0))
    _set_input(bsdf, "Roughness", 0.02)
    _set_input(bsdf, "IOR", 1.33)
    _set_input(bsdf, "Transmission Weight", 1.0)
    clear = tree.nodes.new("ShaderNodeBsdfTransparent")
    clear.location = (0, -100)
    light_path = tree.nodes.new("ShaderNodeLightPath")
    light_path.location = (-400, 500)
    surface = tree.nodes.new("ShaderNodeMixShader")
    surface.label = "Transparent for shadows"
    surface.location = (250, 200)
    links.new(light_path.outputs["Is Shadow Ray"], surface.inputs["Fac"])
    links.new(bsdf.outputs["BSDF"], surface.inputs[1])
    links.new(clear.outputs["BSDF"], surface.inputs[2])
    # The slab's bottom and sides only close the volume: opaque black, as the water column
    # has absorbed everything before them; they keep light from below the horizon out of
    # the water where no terrain covers it. They are told from the surface by their
    # object-space height (a normal would be flipped for rays that meet the surface from below).
    coordinates = tree.nodes.new("ShaderNodeTexCoord")
    coordinates.location = (-600, -300)
    position = tree.nodes.new("ShaderNodeSeparateXYZ")
    position.location = (-400, -300)
    links.new(coordinates.outputs["Object"], position.inputs["Vector"])
    surface_level = tree.nodes.new("ShaderNodeValue")
    surface_level.label = surface_level.name = "Below the Surface"
    surface_level.location = (-400, -500)
    surface_level.outputs[0].default_value = water_level - 0.01 * max(thickness, 1e-3)
    bottom = _math(tree, "LESS_THAN", (-200, -300), position.outputs["Z"], surface_level.outputs[0])
    bottom.label = "Slab bottom or side"
    black = tree.nodes.new("ShaderNodeBsdfDiffuse")
    black.location = (0, -450)
    _set_input(black, "Color", (0.0, 0.0, 0.0, 1.0))
    boundary = tree.nodes.new("ShaderNodeMixShader")
    boundary.label = "Surface or bottom"
    boundary.location = (450, 100)
    links.new(bottom.outputs["Value"], boundary.inputs["Fac"])
    links.new(surface.outputs["Shader"], boundary.inputs[1])
    links.new(black.outputs["BSDF"], boundary.inputs[2])
    links.new(boundary.outputs["Shader"], output.inputs["Surface"])

    absorption = tree.nodes.new("ShaderNodeVolumeAbsorption")
    absorption.name = absorption.label = "Water Absorption"
    absorption.location = (0, -650)
    glow = tree.nodes.new("ShaderNodeEmission")
    glow.name = glow.label = "Water Glow"
    glow.location = (0, -850)
    volume = tree.nodes.new("ShaderNodeAddShader")
    volume.location = (350, -700)
    links.new(absorption.outputs["Volume"], volume.inputs[0])
    links.new(glow.outputs["Emission"], volume.inputs[1])
    links.new(volume.outputs["Shader"], output.inputs["Volume"])
    set_water_vertical_scale(material, vertical_scale)
    material.diffuse_color = (0.3, 0.6, 0.8, 0.4)
    stamp_material(material)
    return material


def _water_slab(water, prepared):
    """Solidify the water plane downwards into a closed slab below the deepest ground."""
    modifier = water.modifiers.get(WATER_SLAB_MODIFIER)
    if modifier is None or modifier.type != "SOLIDIFY":
        if modifier is not None:
            water.modifiers.remove(modifier)
        modifier = water.modifiers.new(WATER_SLAB_MODIFIER, "SOLIDIFY")
    modifier.thickness = prepared.water_depth
    modifier.offset = -1.0  # below the surface (the plane's normal is +Z)
    # No rim faces: the sides lie a grid size beyond the terrain, where no light arrives
    # unabsorbed; with them, Cycles showed a hazy reflection and a stray sun highlight.
    modifier.use_rim = False
    modifier.use_even_offset = False
    return modifier


def build(scene, prepared, region_names, region_colours, island_scene, island_object=None, water_object=None):
    """Write *prepared* (an ``atoll.island_surface.IslandSurface``) into bpy.data and *scene*,
    storing *island_scene* (the scene dict it was made from) on the island object; returns
    ``(island_object, water_object)``.

    A re-run updates *island_object* and *water_object* (the ones the sketch made last) or the
    objects called "Atoll Island" and "Atoll Water": they keep their names, transforms,
    modifiers and the materials an artist gave them. The Atoll materials are rebuilt with the new
    values, unless the artist edited their nodes (then they are kept as they are).

    New data-blocks come first; if any of them fails, those made here are removed
    before re-raising, and the objects are only switched over once all exist.
    """
    island_target = target_object(ISLAND_NAME, island_object)
    water_target = target_object(WATER_NAME, water_object)
    new_meshes = []
    new_materials = []
    try:
        island_mesh = _island_mesh(prepared)
        new_meshes.append(island_mesh)
        water_mesh = _water_mesh(prepared)
        new_meshes.append(water_mesh)
        for name in (ISLAND_MATERIAL_NAME, WATER_MATERIAL_NAME):
            if bpy.data.materials.get(name) is None:
                new_materials.append(bpy.data.materials.new(name))
        island_material = edited_by_artist(ISLAND_MATERIAL_NAME) or build_island_material(
            region_names,
            region_colours,
            prepared.water_level,
            prepared.photic_depth,
            crest_start=prepared.crest_start,
            peak=prepared.peak,
        )
        water_material = edited_by_artist(WATER_MATERIAL_NAME) or build_water_material(
            water_level=prepared.water_level, thickness=prepared.water_depth
        )
        for material in _materials_for(island_target, island_material):
            island_mesh.materials.append(material)
        for material in _materials_for(water_target, water_material):
            water_mesh.materials.append(material)
    except Exception:
        for mesh in new_meshes:
            bpy.data.meshes.remove(mesh)
        for material in new_materials:
            bpy.data.materials.remove(material)
        raise
    collection = ensure_collection(scene)
    island = _put_mesh(scene, collection, ISLAND_NAME, island_mesh, island_target)
    water = _put_mesh(scene, collection, WATER_NAME, water_mesh, water_target)
    _water_slab(water, prepared)
    # Shadow rays pass the surface (transparent for them) and are absorbed by the column.
    water.visible_shadow = True
    water[WATER_SURFACE_PROPERTY] = float(prepared.water_level)
    island[SCENE_PROPERTY] = json.dumps(island_scene)
    return island, water


def mesh_grid_heights(obj, island):
    """The heights [m] (ny, nx) float32 of *obj*'s mesh when it is still *island*'s grid: one vertex
    per sample, in the grid's order, at the sample's x and y (to a thousandth of a cell) in the
    mesh's own coordinates; their z is what an Erode or the artist's sculpting left. None when the
    mesh no longer is that grid (a resampled or volumetric result)."""
    mesh = obj.data if obj is not None and obj.type == "MESH" else None
    ny, nx = island.height.shape
    if mesh is None or len(mesh.vertices) != nx * ny:
        return None
    co = np.empty(nx * ny * 3, dtype=np.float32)
    mesh.attributes["position"].data.foreach_get("vector", co)
    co = co.reshape(ny, nx, 3)
    xs, ys = island.positions()
    tolerance = 1e-3 * min(island.cell_size)
    if np.abs(co[..., 0] - xs).max() > tolerance or np.abs(co[..., 1] - ys).max() > tolerance:
        return None
    return np.ascontiguousarray(co[..., 2])


def grid_attribute(obj, name, shape):
    """The FLOAT vertex attribute *name* of *obj*'s mesh as a (ny, nx) float32 grid (vertex
    k = j * nx + i), or None when the mesh has no such attribute or not ny * nx vertices."""
    attribute = obj.data.attributes.get(name) if obj is not None and obj.type == "MESH" else None
    ny, nx = shape
    if attribute is None or attribute.domain != "POINT" or attribute.data_type != "FLOAT" or len(attribute.data) != nx * ny:
        return None
    values = np.empty(nx * ny, dtype=np.float32)
    attribute.data.foreach_get("value", values)
    return values.reshape(ny, nx)


def stored_scene(obj):
    """The scene dict stored on an island object by ``build()``, or None."""
    text = obj.get(SCENE_PROPERTY) if obj is not None else None
    return None if text is None else json.loads(text)
