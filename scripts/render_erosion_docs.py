"""Renders the erosion pictures of docs/erosion.md with Cycles: the demo island before and after
rain erosion through the add-on's Erode operator (same camera, sun and sky as the demo), and a
rock mesh before and after rain on its own surface (Terrain: Mesh Surface), coloured by the
``erosion`` attribute the operator writes.

    PYTHONPATH=build/python .venv/bin/python scripts/render_erosion_docs.py [--out docs/images] [--samples 24]
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bpy  # noqa: E402
import numpy as np  # noqa: E402
import render_demo as demo  # noqa: E402  (imports bpy first)
from mathutils import Vector  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=os.path.join(ROOT, "docs", "images"))
    parser.add_argument("--samples", type=int, default=24)
    parser.add_argument("--resolution", type=int, default=256)
    parser.add_argument("--particles", type=int, default=4000)
    parser.add_argument("--iterations", type=int, default=6)
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    demo.reset_file()
    addon = demo.register_addon()
    try:
        island = demo.build_island(resolution=args.resolution)
        demo.stage(island, 640, 360)
        before = demo.render(os.path.join(args.out, "erosion_before.png"), args.samples)
        print(before, flush=True)
        bpy.context.view_layer.objects.active = island
        island.select_set(True)
        result = bpy.ops.atoll.erode(preset="rain", particles=args.particles, iterations=args.iterations)
        if result != {"FINISHED"}:
            raise RuntimeError(f"Erode returned {result}")
        after = demo.render(os.path.join(args.out, "erosion_after.png"), args.samples)
        print(after, flush=True)
        print(bpy.context.scene.atoll_erosion.last_balance, flush=True)
    finally:
        addon.unregister()
    render_rock(args)
    return 0


def _rock_material():
    """Grey rock, turned rust where the ``erosion`` attribute says matter was worn away."""
    material = bpy.data.materials.new("Rock")
    if material.node_tree is None:
        material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.clear()
    attribute = nodes.new("ShaderNodeAttribute")
    attribute.attribute_name = "erosion"
    ramp = nodes.new("ShaderNodeValToRGB")
    ramp.color_ramp.elements[0].color = (0.12, 0.11, 0.10, 1.0)
    ramp.color_ramp.elements[1].position = 0.3  # metres worn away for the full colour
    ramp.color_ramp.elements[1].color = (0.40, 0.10, 0.03, 1.0)
    shader = nodes.new("ShaderNodeBsdfPrincipled")
    shader.inputs["Roughness"].default_value = 0.9
    output = nodes.new("ShaderNodeOutputMaterial")
    links.new(attribute.outputs["Fac"], ramp.inputs["Fac"])
    links.new(ramp.outputs["Color"], shader.inputs["Base Color"])
    links.new(shader.outputs["BSDF"], output.inputs["Surface"])
    return material


def render_rock(args):
    """A lumpy rock (an icosphere with seeded bumps), before and after rain on its own surface."""
    demo.reset_file()
    addon = demo.register_addon()
    try:
        bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=5, radius=6.0, location=(0.0, 0.0, 5.0))
        rock = bpy.context.active_object
        rock.name = "Rock"
        co = np.zeros(len(rock.data.vertices) * 3, dtype=np.float32)
        rock.data.vertices.foreach_get("co", co)
        co = co.reshape(-1, 3)
        unit = co / np.linalg.norm(co, axis=1, keepdims=True)
        rng = np.random.default_rng(7)
        bumps = sum(
            a * np.sin(unit @ rng.normal(size=3) * f + rng.uniform(0, 6.3)) for a, f in ((0.6, 2.0), (0.3, 4.0), (0.12, 9.0))
        )
        co = co * (1.0 + bumps[:, None] / 6.0) * np.array([1.3, 1.0, 0.8])
        rock.data.vertices.foreach_set("co", co.astype(np.float32).ravel())
        rock.data.update()
        rock.data.shade_smooth()
        rock.data.materials.append(_rock_material())
        bpy.ops.mesh.primitive_plane_add(size=60.0, location=(0.0, 0.0, 0.0))
        scene = bpy.context.scene
        scene.render.resolution_x, scene.render.resolution_y = 640, 400
        corners = [rock.matrix_world @ Vector(c) for c in rock.bound_box]
        demo.add_camera(scene, rock.matrix_world @ Vector((0.0, 0.0, 0.0)), corners, elevation_deg=25.0)
        demo.add_sun(scene)
        demo.add_sky(scene)
        demo.colour_management(scene)
        for other in bpy.context.selected_objects:
            other.select_set(False)
        bpy.context.view_layer.objects.active = rock
        rock.select_set(True)
        print(demo.render(os.path.join(args.out, "erosion_rock_before.png"), args.samples), flush=True)
        # Weathering rather than a storm: gentle drops, so the rock keeps its shape and shows where
        # the water wears it (the top and the ledges the drops run over).
        result = bpy.ops.atoll.erode(
            terrain="MESH",
            preset="rain",
            particles=400,
            iterations=2,
            particle_radius=0.8,
            erosion_factor=0.1,
            use_island_water_level=False,
            water_level=-100.0,
            overrides='{"max_bounces": 40}',
        )
        if result != {"FINISHED"}:
            raise RuntimeError(f"Erode returned {result}")
        print(demo.render(os.path.join(args.out, "erosion_rock_after.png"), args.samples), flush=True)
        print(bpy.context.scene.atoll_erosion.last_balance, flush=True)
    finally:
        addon.unregister()


if __name__ == "__main__":
    demo.run_script(main, "render_erosion_docs")
