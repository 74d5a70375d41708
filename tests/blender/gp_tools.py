"""Small helpers the tests use to inspect and damage grease-pencil sketches."""

import types

import bpy
import numpy as np

from addon import scene_build


def drawing(obj, layer_name):
    """The first drawing of a layer."""
    return obj.data.layers[layer_name].frames[0].drawing


def positions(obj, layer_name):
    """All point positions of a layer's drawing, (n, 3) float32 (layer space)."""
    d = drawing(obj, layer_name)
    n = d.attributes.domain_size("POINT")
    flat = np.zeros(n * 3, dtype=np.float32)
    if n:
        d.attributes["position"].data.foreach_get("vector", flat)
    return flat.reshape(-1, 3)


def set_positions(obj, layer_name, points):
    d = drawing(obj, layer_name)
    d.attributes["position"].data.foreach_set("vector", np.asarray(points, dtype=np.float32).ravel())
    d.tag_positions_changed()


def snapshot():
    """What an operator that fails must leave exactly as it was."""
    island = bpy.data.objects.get(scene_build.ISLAND_NAME)
    return {
        "objects": sorted(o.name for o in bpy.data.objects),
        "meshes": sorted(m.name for m in bpy.data.meshes),
        "materials": sorted(m.name for m in bpy.data.materials),
        "collections": sorted(c.name for c in bpy.data.collections),
        "island_vertices": len(island.data.vertices) if island is not None else None,
        "island_mesh": island.data.name if island is not None else None,
        "island_scene": island.get(scene_build.SCENE_PROPERTY) if island is not None else None,
        "stats": bpy.context.scene.atoll.last_stats,
    }


def mesh_attribute(mesh, name, dtype):
    attribute = mesh.attributes[name]
    values = np.zeros(len(attribute.data), dtype=dtype)
    attribute.data.foreach_get("value", values)
    return values


def world_vertices(obj):
    mesh = obj.data
    co = np.zeros(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3).astype(np.float64)
    m = np.array(obj.matrix_world)
    return co @ m[:3, :3].T + m[:3, 3]


class LayoutRecorder:
    """A stand-in for bpy's UILayout that records what a panel or operator draws (labels,
    operators, properties) and checks that each exists, icons included."""

    def __init__(self, log):
        self.log = log
        self.alert = False
        self.active = True
        self.scale_y = 1.0
        self.use_property_split = False
        self.use_property_decorate = True

    def _child(self, *args, **kwargs):
        return LayoutRecorder(self.log)

    box = column = row = _child

    @staticmethod
    def _icon(icon):
        icons = bpy.types.UILayout.bl_rna.functions["label"].parameters["icon"].enum_items.keys()
        assert icon in icons, icon

    def label(self, text="", icon="NONE"):
        self._icon(icon)
        self.log.append(("label", text))

    def operator(self, idname, text=None, icon="NONE"):
        self._icon(icon)
        module, name = idname.split(".")
        assert hasattr(getattr(bpy.ops, module), name), idname
        self.log.append(("operator", idname))
        return types.SimpleNamespace()

    def operator_menu_enum(self, idname, property, text=None, icon="NONE"):
        self._icon(icon)
        module, name = idname.split(".")
        operator = getattr(getattr(bpy.ops, module), name)
        assert property in operator.get_rna_type().properties, (idname, property)
        self.log.append(("operator", idname))

    def prop(self, owner, name, text=None):
        assert name in owner.bl_rna.properties, name
        self.log.append(("prop", name))


def activate(obj):
    """Makes *obj* the only selected object and the active one; returns it."""
    for other in bpy.context.selected_objects:
        other.select_set(False)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    return obj


class FakeWindowManager:
    """Stands in for a window manager: records the timers and modal handlers an operator adds."""

    def __init__(self):
        self.timers, self.handlers, self.removed = [], [], []

    def event_timer_add(self, step, window=None):
        assert window is not None
        self.timers.append(types.SimpleNamespace(time_step=step))
        return self.timers[-1]

    def event_timer_remove(self, timer):
        self.removed.append(timer)

    def modal_handler_add(self, operator):
        self.handlers.append(operator)
        return True


def event(kind, value="NOTHING"):
    """A stand-in event (bpy.types.Event has no timer field)."""
    return types.SimpleNamespace(type=kind, value=value)
