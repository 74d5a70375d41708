"""Vertical exaggeration of the preview: a Geometry Nodes modifier, last in the stack of every
Atoll terrain and water object, that scales heights about the water level,
``z' = L + k (z - L)``. The meshes themselves keep their real heights: Export writes them, and
the readers that take a terrain after its modifiers (Erode on a mesh, the ecosystem's masks)
undo the scale first (``true_heights``), so no result depends on k.
"""

import bpy
import numpy as np

MODIFIER_NAME = "Atoll Vertical Exaggeration"
NODE_GROUP_NAME = "Atoll Vertical Exaggeration"
FACTOR_SOCKET, LEVEL_SOCKET = "Exaggeration", "Water Level"
#: Custom properties that mark the objects Atoll made: islands, eroded terrains, the water
#: surface, the ecosystem's objects.
MARKERS = ("atoll_scene", "atoll_erosion", "atoll_water_surface", "atoll_ecosystem_type", "atoll_ecosystem_part")
_SHAPES = ("MESH", "CURVE", "CURVES", "POINTCLOUD")
MAX_FACTOR = 50.0


def _node_group():
    """The node group, made once per file: Set Position with the offset (0, 0, (k - 1)(z - L))."""
    group = bpy.data.node_groups.get(NODE_GROUP_NAME)
    if group is not None and group.bl_idname == "GeometryNodeTree":
        return group
    group = bpy.data.node_groups.new(NODE_GROUP_NAME, "GeometryNodeTree")
    interface = group.interface
    interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    factor = interface.new_socket(FACTOR_SOCKET, in_out="INPUT", socket_type="NodeSocketFloat")
    factor.default_value, factor.min_value, factor.max_value = 1.0, 0.01, MAX_FACTOR
    level = interface.new_socket(LEVEL_SOCKET, in_out="INPUT", socket_type="NodeSocketFloat")
    level.default_value = 0.0
    interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    nodes, links = group.nodes, group.links
    inputs, outputs = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    position, split = nodes.new("GeometryNodeInputPosition"), nodes.new("ShaderNodeSeparateXYZ")
    above, gain, offset = nodes.new("ShaderNodeMath"), nodes.new("ShaderNodeMath"), nodes.new("ShaderNodeMath")
    above.operation, gain.operation, offset.operation = "SUBTRACT", "SUBTRACT", "MULTIPLY"
    join, move = nodes.new("ShaderNodeCombineXYZ"), nodes.new("GeometryNodeSetPosition")
    links.new(position.outputs["Position"], split.inputs[0])
    links.new(split.outputs["Z"], above.inputs[0])
    links.new(inputs.outputs[LEVEL_SOCKET], above.inputs[1])  # z - L
    links.new(inputs.outputs[FACTOR_SOCKET], gain.inputs[0])
    gain.inputs[1].default_value = 1.0  # k - 1
    links.new(above.outputs[0], offset.inputs[0])
    links.new(gain.outputs[0], offset.inputs[1])
    links.new(offset.outputs[0], join.inputs["Z"])
    links.new(inputs.outputs["Geometry"], move.inputs["Geometry"])
    links.new(join.outputs[0], move.inputs["Offset"])
    links.new(move.outputs["Geometry"], outputs.inputs[0])
    for index, node in enumerate((inputs, position, split, above, gain, offset, join, move, outputs)):
        node.location = (200.0 * index, 0.0)
    return group


def _identifier(group, name):
    return next(item.identifier for item in group.interface.items_tree if item.item_type == "SOCKET" and item.name == name)


def modifier_of(obj):
    """The exaggeration modifier of *obj*, or None."""
    modifier = obj.modifiers.get(MODIFIER_NAME) if obj is not None and hasattr(obj, "modifiers") else None
    return modifier if modifier is not None and modifier.type == "NODES" else None


def factor_of(obj):
    """``(k, L)``: the exaggeration *obj* shows in the viewport, ``(1, 0)`` without one."""
    modifier = modifier_of(obj)
    if modifier is None or not modifier.show_viewport or modifier.node_group is None:
        return 1.0, 0.0
    group = modifier.node_group
    return float(modifier[_identifier(group, FACTOR_SOCKET)]), float(modifier[_identifier(group, LEVEL_SOCKET)])


def set_exaggeration(obj, factor, water_level):
    """Show *obj* with heights scaled by *factor* about *water_level* [m]; 1 removes the modifier."""
    modifier = modifier_of(obj)
    if factor == 1.0:
        if modifier is not None:
            obj.modifiers.remove(modifier)
        return
    if modifier is None:
        modifier = obj.modifiers.new(MODIFIER_NAME, "NODES")
        modifier.node_group = _node_group()
    if obj.modifiers[-1] != modifier:  # last: it scales what the other modifiers made
        obj.modifiers.move(list(obj.modifiers).index(modifier), len(obj.modifiers) - 1)
    group = modifier.node_group
    modifier[_identifier(group, FACTOR_SOCKET)] = float(factor)
    modifier[_identifier(group, LEVEL_SOCKET)] = float(water_level)
    obj.update_tag()


def atoll_objects(scene):
    """The objects of *scene* that Atoll made (islands, eroded terrains, the water, the ecosystem)."""
    return [obj for obj in scene.objects if obj.type in _SHAPES and any(key in obj for key in MARKERS)]


def apply_to_scene(scene, factor, water_level):
    """Give every Atoll object of *scene* the exaggeration *factor* about *water_level* [m]."""
    for obj in atoll_objects(scene):
        set_exaggeration(obj, float(factor), float(water_level))


def true_heights(obj, local_positions):
    """*local_positions* (n, 3) of *obj*'s evaluated mesh with the exaggeration undone."""
    factor, level = factor_of(obj)
    if factor == 1.0:
        return local_positions
    out = np.array(local_positions, dtype=np.float64, copy=True)
    out[:, 2] = level + (out[:, 2] - level) / factor
    return out


def other_modifiers(obj):
    """The modifiers of *obj* that show in the viewport, the exaggeration left out."""
    return [m for m in obj.modifiers if m.show_viewport and m.name != MODIFIER_NAME]


def show(scene):
    """Apply the sidebar's exaggeration (``scene.atoll.vertical_exaggeration``, about its water
    level) to every Atoll object of *scene*, and keep the Atoll water column looking as deep as
    the data says (its absorption divided by k) unless the artist edited that material."""
    from . import scene_build

    settings = getattr(scene, "atoll", None)
    if settings is None:
        return
    factor = float(settings.vertical_exaggeration)
    apply_to_scene(scene, factor, settings.water_level)
    material = bpy.data.materials.get(scene_build.WATER_MATERIAL_NAME)
    if material is None or material.node_tree is None or scene_build.edited_by_artist(material.name):
        return
    if scene_build.SIGNATURE_PROPERTY in material and "Water Absorption" in material.node_tree.nodes:
        scene_build.set_water_vertical_scale(material, factor)
        scene_build.stamp_material(material)
