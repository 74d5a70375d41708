"""Renders the ecosystem pictures of docs/ecosystem.md with Cycles: each shipped scene of
presets/ecosystem/scenes/ run by the engine, its objects and fields written into the scene by the
add-on's ecosystem_build (as Grow Ecosystem writes them), the terrain showing the materials
(Show Materials), seen from the south-east under the demo's sun and sky.

    PYTHONPATH=build/python .venv/bin/python scripts/render_ecosystem_docs.py [--out docs/images] [--samples 16]

Cycles does not render a mesh's loose vertices, so each point skeleton is drawn as a small sphere
of its type's radius in its type's colour; curves and regions are the add-on's bevelled curves.
The water is left out so that what grows under it shows. Prints each PNG and its render time.
"""

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bpy  # noqa: E402
import numpy as np  # noqa: E402
import render_demo as demo  # noqa: E402  (imports bpy first)
from mathutils import Vector  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENES = os.path.join(ROOT, "presets", "ecosystem", "scenes")
SUN_STRENGTH = 3.0
SKY_COLOUR = (0.16, 0.19, 0.24)
EXPOSURE = 0.0  # stops
#: scene -> vertical exaggeration of the picture (display only)
Z_SCALE = {"colonies": 2.0, "canyon": 1.5, "coral_island": 3.0, "falling_sea": 2.0, "scoured_reef": 1.0}


def terrain_object(result, name):
    """The result's heights (with the objects' height modifiers) as a grid mesh, vertex k = j nx + i."""
    import atoll

    height = np.asarray(result.height, dtype=np.float64)
    ny, nx = height.shape
    (x0, y0), (dx, dy) = result.origin, result.cell_size
    jj, ii = np.mgrid[0:ny, 0:nx]
    vertices = np.column_stack([x0 + ii.ravel() * dx, y0 + jj.ravel() * dy, height.ravel()])
    k = (jj[:-1, :-1] * nx + ii[:-1, :-1]).ravel()
    faces = np.column_stack([k, k + 1, k + nx + 1, k + nx])
    from addon import erosion_build

    obj = bpy.data.objects.new(name, erosion_build.new_mesh(name, vertices, faces))
    bpy.context.scene.collection.objects.link(obj)
    for polygon in obj.data.polygons:
        polygon.use_smooth = True
    grid = atoll.mesh_grid.HeightGrid(result.height, tuple(result.origin), tuple(result.cell_size), "GRID")
    return obj, grid


def spheres_for_points(collection, radius_of):
    """Each points mesh of the collection gets a sphere per vertex, of its type's radius."""
    import bmesh  # after bpy

    from addon import ecosystem_build

    for obj in list(collection.objects):
        if obj.type != "MESH" or obj.get(ecosystem_build.SKELETON_PROPERTY) != "point":
            continue
        radius = radius_of(obj[ecosystem_build.TYPE_PROPERTY])
        bm = bmesh.new()
        for v in obj.data.vertices:  # round in the picture: placed in world space, not scaled with the points
            made = bmesh.ops.create_icosphere(bm, subdivisions=2, radius=radius)
            bmesh.ops.translate(bm, verts=made["verts"], vec=obj.matrix_world @ v.co)
        mesh = bpy.data.meshes.new(obj.name + " spheres")
        bm.to_mesh(mesh)
        bm.free()
        mesh.materials.append(obj.data.materials[0] if obj.data.materials else None)
        for polygon in mesh.polygons:
            polygon.use_smooth = True
        collection.objects.link(bpy.data.objects.new(obj.name + " spheres", mesh))


def plain_world(scene):
    """A dim, even sky: the sun does the lighting, the sky only lifts the shadows."""
    world = bpy.data.worlds.new("Ecosystem Sky")
    if world.node_tree is None:
        world.use_nodes = True
    background = next(n for n in world.node_tree.nodes if n.bl_idname == "ShaderNodeBackground")
    background.inputs["Color"].default_value = (*SKY_COLOUR, 1.0)
    background.inputs["Strength"].default_value = 1.0
    scene.world = world


def frame(result, z_scale):
    """(centre, points to frame): the box around the point objects (all objects when there are
    fewer than ten), widened by half and to at least a third of the terrain, from the terrain's lowest to its
    highest point."""
    height = np.asarray(result.height)
    ny, nx = height.shape
    (x0, y0), (dx, dy) = result.origin, result.cell_size
    lo, hi = np.array([x0, y0]), np.array([x0 + (nx - 1) * dx, y0 + (ny - 1) * dy])
    framed = [o for o in result.objects if o["skeleton"] == "point"]
    framed = framed if len(framed) >= 10 else list(result.objects)
    points = np.concatenate([np.asarray(o["points"]).reshape(-1, 2) for o in framed]) if framed else None
    a, b = (points.min(axis=0), points.max(axis=0)) if points is not None else (lo, hi)
    middle, half = 0.5 * (a + b), np.maximum(0.75 * (b - a), (hi - lo) / 6.0)
    a, b = np.maximum(middle - half, lo), np.minimum(middle + half, hi)
    top, low = float(height.max()) * z_scale, float(height.min()) * z_scale
    corners = [Vector((x, y, z)) for x in (a[0], b[0]) for y in (a[1], b[1]) for z in (low, top)]
    return Vector((*middle, 0.5 * (low + top))), corners


def render_scene(name, args):
    import atoll
    from addon import ecosystem_build, ecosystem_inputs

    demo.reset_file()
    addon = demo.register_addon()
    try:
        with open(os.path.join(SCENES, f"{name}.json")) as f:
            scene = json.load(f)
        result = atoll.run_ecosystem(scene)
        obj, grid = terrain_object(result, f"Terrain {name}")
        section = json.loads(result.section_json)
        plan = ecosystem_inputs.EcosystemPlan(
            scene={"ecosystem": section},
            grid=grid,
            source_name=obj.name,
            water_level=float(result.water_level),
            vertex_count=len(obj.data.vertices),
            show_currents=False,
        )
        prepared = ecosystem_build.prepare_result(plan, result)
        collection = ecosystem_build.apply_ecosystem(bpy.context, plan, prepared, show_materials=True)
        types = section["definitions"]["types"]
        cell = min(result.cell_size)
        z_scale = Z_SCALE.get(name, 1.0)
        for o in [obj, *collection.all_objects]:
            o.scale.z = z_scale
            o.location.z *= z_scale
        bpy.context.view_layer.update()
        spheres_for_points(collection, lambda t: max(float(types[t].get("target_radius", cell)), 0.6 * cell))
        centre, corners = frame(result, z_scale)
        bscene = bpy.context.scene
        bscene.render.resolution_x, bscene.render.resolution_y = args.width, args.height
        bscene.render.resolution_percentage = 100
        bscene.render.film_transparent = False
        demo.add_camera(bscene, centre, corners, elevation_deg=45.0)
        demo.add_sun(bscene, strength=SUN_STRENGTH)
        plain_world(bscene)
        demo.colour_management(bscene)
        bscene.view_settings.exposure = EXPOSURE
        start = time.monotonic()
        out = demo.render(os.path.join(args.out, f"ecosystem_{name}_cycles.png"), args.samples, denoise=not args.no_denoise)
        print(out, f"{time.monotonic() - start:.1f} s", prepared.summary, flush=True)
    finally:
        addon.unregister()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=os.path.join(ROOT, "docs", "images"))
    parser.add_argument("--samples", type=int, default=16)
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=360)
    parser.add_argument("--scene", action="append", help="only this scene (repeatable)")
    parser.add_argument("--no-denoise", action="store_true", help="skip OpenImageDenoise")
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    names = args.scene or sorted(n[:-5] for n in os.listdir(SCENES) if n.endswith(".json"))
    for name in names:
        render_scene(name, args)
    return 0


if __name__ == "__main__":
    demo.run_script(main, "render_ecosystem_docs")
