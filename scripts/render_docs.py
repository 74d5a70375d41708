#!/usr/bin/env python
"""Render the pictures of the docs into docs/images/ with Cycles on the CPU.

    PYTHONPATH=build/python .venv/bin/python scripts/render_docs.py [--out docs/images] [--quick]

Everything comes from the add-on and the engine, nothing is modelled by hand:

* ``sketch_top.png``, ``sketch_profile.png``: the default sketch made by New Island
  Sketch. Cycles does not render grease pencil, so each layer's strokes (read with the
  add-on's ``sketch.read_layer_strokes``) become curve objects with a small bevel and
  an emission material in the layer's colour, seen by an orthographic camera from the
  top (rings and wind) and from the front (the profile, over a faint water-level line).
* ``island_render.png`` (800 × 450): Island from Sketch on that sketch, staged as
  ``render_demo.py`` does (camera from the south-east, sun, sky, Z scale 3).
* ``subsidence_0.png``, ``subsidence_50.png``, ``subsidence_90.png``: the same island
  with Subsidence λ = 0, 0.5, 0.9, one camera for all three.
* ``preset_fringing_reef.png``, ``preset_barrier_reef.png``, ``preset_atoll.png``: the
  island presets applied to the sketch (Island Preset), with the subsidence pictures' camera.
* ``wind_off.png``, ``wind_on.png``: the default scene (``atoll.default_scene()``)
  without (``"wind": []``) and with its wind strokes, generated with
  ``atoll.generate_island`` and built with the add-on's ``scene_build``, seen from the
  top; ``wind_on`` draws the strokes over it.

--quick renders at a quarter of the samples (for trying things out). Prints each
PNG's path and its render time.
"""

import argparse
import math
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
for _path in (ROOT, os.path.join(ROOT, "build", "python"), os.path.join(ROOT, "scripts")):
    if _path not in sys.path:
        sys.path.insert(0, _path)

import bpy  # noqa: E402  (bpy before anything that may load native code)
import numpy as np  # noqa: E402
import render_demo as demo  # noqa: E402

OUT = os.path.join(ROOT, "docs", "images")
RESOLUTION = 384  # height-field samples per side for the docs' islands
MAX_BYTES = 300 * 1024  # the docs' size limit for one picture
SKETCH_BACKGROUND = (0.012, 0.016, 0.026)
STROKE_PIXELS = 2.2  # bevel radius of the sketch curves, in pixels
WATER_LINE_COLOUR = (0.15, 0.35, 0.6)


# --------------------------------------------------------------------------------------
# Sketch strokes -> curves
# --------------------------------------------------------------------------------------


def _emission_material(name, colour, strength=1.0):
    material = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    if material.node_tree is None:
        material.use_nodes = True
    tree = material.node_tree
    tree.nodes.clear()
    output = tree.nodes.new("ShaderNodeOutputMaterial")
    emission = tree.nodes.new("ShaderNodeEmission")
    emission.inputs["Color"].default_value = (*colour[:3], 1.0)
    emission.inputs["Strength"].default_value = strength
    tree.links.new(emission.outputs["Emission"], output.inputs["Surface"])
    if hasattr(material, "cycles") and hasattr(material.cycles, "emission_sampling"):
        material.cycles.emission_sampling = "NONE"  # drawn strokes, not lights
    return material


def _display_colour(colour):
    """The layer colour brightened to full value (same hue), so dark layers read on black."""
    peak = max(max(colour[:3]), 1e-6)
    return tuple(min(1.0, c / peak * 0.95) for c in colour[:3])


def layer_colour(sketch_object, layer_name):
    """Colour of a sketch layer: its strokes' grease-pencil material."""
    from addon import sketch

    drawing = sketch._layer_drawing(sketch_object.data.layers[layer_name], None)
    index = 0
    if drawing is not None and drawing.attributes.domain_size("CURVE") > 0:
        index = drawing.strokes[0].material_index
    materials = sketch_object.data.materials
    if index < len(materials) and materials[index] is not None and materials[index].grease_pencil:
        return tuple(materials[index].grease_pencil.color[:3])
    return (0.8, 0.8, 0.8)


def curve_object(name, strokes, radius, colour, collection, brighten=True):
    """A bevelled curve object through *strokes* (``[(points (n, 3), cyclic), ...]``, world)."""
    data = bpy.data.curves.new(name, "CURVE")
    data.dimensions = "3D"
    data.bevel_depth = radius
    data.bevel_resolution = 2
    data.use_fill_caps = True
    for points, cyclic in strokes:
        points = np.asarray(points, dtype=np.float64)
        if len(points) < 2:
            continue
        spline = data.splines.new("POLY")
        spline.points.add(len(points) - 1)
        spline.points.foreach_set("co", np.column_stack([points, np.ones(len(points))]).ravel())
        spline.use_cyclic_u = bool(cyclic)
    data.materials.append(_emission_material(f"Atoll Docs {name}", _display_colour(colour) if brighten else colour))
    obj = bpy.data.objects.new(name, data)
    obj.visible_shadow = False
    collection.objects.link(obj)
    return obj


def sketch_curves(sketch_object, layer_names, radius, collection):
    """One curve object per layer of the sketch, in its colour."""
    from addon import sketch

    objects = []
    for layer_name in layer_names:
        strokes = sketch.read_layer_strokes(sketch_object, layer_name)
        if strokes:
            objects.append(
                curve_object(f"Sketch {layer_name}", strokes, radius, layer_colour(sketch_object, layer_name), collection)
            )
    return objects


def _bounds(objects_points):
    points = np.concatenate([np.asarray(p, dtype=np.float64).reshape(-1, 3) for p in objects_points])
    return points.min(axis=0), points.max(axis=0)


def ortho_camera(scene, name, location, rotation, ortho_scale):
    data = bpy.data.cameras.new(name)
    data.type = "ORTHO"
    data.ortho_scale = ortho_scale
    data.clip_start = 1.0
    data.clip_end = 1e5
    camera = bpy.data.objects.new(name, data)
    camera.location = location
    camera.rotation_euler = rotation
    scene.collection.objects.link(camera)
    scene.camera = camera
    return camera


def flat_world(scene, colour):
    world = bpy.data.worlds.new("Atoll Docs Background")
    if world.node_tree is None:
        world.use_nodes = True
    background = world.node_tree.nodes.get("Background") or world.node_tree.nodes.new("ShaderNodeBackground")
    background.inputs["Color"].default_value = (*colour, 1.0)
    background.inputs["Strength"].default_value = 1.0
    output = next((n for n in world.node_tree.nodes if n.bl_idname == "ShaderNodeOutputWorld"), None)
    if output is None:
        output = world.node_tree.nodes.new("ShaderNodeOutputWorld")
    if not output.inputs["Surface"].is_linked:
        world.node_tree.links.new(background.outputs["Background"], output.inputs["Surface"])
    scene.world = world
    return world


def _size(scene, width, height):
    scene.render.resolution_x = width
    scene.render.resolution_y = height
    scene.render.resolution_percentage = 100


def _remove(objects):
    for obj in objects:
        data = obj.data
        bpy.data.objects.remove(obj)
        if isinstance(data, bpy.types.Curve) and data.users == 0:
            bpy.data.curves.remove(data)
        elif isinstance(data, bpy.types.Camera) and data.users == 0:
            bpy.data.cameras.remove(data)


def render_sketch_top(sketch_object, out, size, samples):
    """The ring and wind layers, from the top."""
    from addon import sketch

    scene = bpy.context.scene
    layers = sketch.layers().RING_LAYERS + (sketch.layers().WIND_LAYER,)
    points = [p for name in layers for p, _ in sketch.read_layer_strokes(sketch_object, name) or []]
    low, high = _bounds(points)
    centre = (low + high) / 2.0
    scale = 1.08 * float(max(high[0] - low[0], high[1] - low[1]))
    collection = scene.collection
    curves = sketch_curves(sketch_object, layers, STROKE_PIXELS * scale / size, collection)
    camera = ortho_camera(scene, "Docs Top", (centre[0], centre[1], high[2] + 1000.0), (0.0, 0.0, 0.0), scale)
    _size(scene, size, size)
    path = demo.render(out, samples, denoise=False)
    _remove(curves + [camera])
    return path


def render_sketch_profile(sketch_object, out, width, height, samples, water_level=0.0):
    """The profile layer from the front (looking north), over a faint water-level line."""
    from addon import sketch

    scene = bpy.context.scene
    points = [p for p, _ in sketch.read_layer_strokes(sketch_object, sketch.layers().PROFILE_LAYER)]
    low, high = _bounds(points)
    centre = (low + high) / 2.0
    scale = 1.1 * float(max(high[0] - low[0], (high[2] - low[2]) * width / height))
    radius = STROKE_PIXELS * scale / width
    y = float(centre[1])
    line = curve_object(
        "Sketch water level",
        [(np.array([[low[0] - scale, y + 2 * radius, water_level], [high[0] + scale, y + 2 * radius, water_level]]), False)],
        0.5 * radius,
        WATER_LINE_COLOUR,
        scene.collection,
        brighten=False,
    )
    curves = sketch_curves(sketch_object, (sketch.layers().PROFILE_LAYER,), radius, scene.collection) + [line]
    camera = ortho_camera(scene, "Docs Front", (centre[0], low[1] - 1000.0, centre[2]), (math.radians(90.0), 0.0, 0.0), scale)
    _size(scene, width, height)
    path = demo.render(out, samples, denoise=False)
    _remove(curves + [camera])
    return path


# --------------------------------------------------------------------------------------
# Islands
# --------------------------------------------------------------------------------------


def island_from_sketch(sketch_object, z_scale, **settings):
    """Island from Sketch on *sketch_object* with the sidebar values *settings*."""
    from addon import scene_build

    values = bpy.context.scene.atoll
    for name, value in settings.items():
        setattr(values, name, value)
    for other in bpy.context.selected_objects:
        other.select_set(False)
    bpy.context.view_layer.objects.active = sketch_object
    if bpy.ops.atoll.island_from_sketch() != {"FINISHED"}:
        raise RuntimeError("Island from Sketch failed")
    island = bpy.data.objects[scene_build.ISLAND_NAME]
    demo.set_z_scale(island, z_scale)  # the water material is rebuilt with every island
    return island


def island_from_scene(scene_dict, z_scale):
    """Generate *scene_dict* with the atoll API and build it with the add-on's scene_build."""
    from addon import engine, scene_build

    atoll = engine.load()
    island = atoll.generate_island(scene_dict)
    prepared = atoll.island_surface.island_surface(island, scene_dict)
    obj, _water = scene_build.build(bpy.context.scene, prepared, atoll.REGIONS, atoll.REGION_COLOURS, scene_dict)
    demo.set_z_scale(obj, z_scale)
    return obj


def top_view(scene, island, size):
    """Orthographic camera straight down on the island, framing its abyss ring."""
    from addon import scene_build

    stored = scene_build.stored_scene(island)
    abyss = np.asarray(stored["island"]["rings"][-1]["points"], dtype=np.float64)
    low, high = abyss.min(axis=0), abyss.max(axis=0)
    centre = (low + high) / 2.0
    scale = 1.12 * float(max(high - low))
    _size(scene, size, size)
    return ortho_camera(scene, "Docs Island Top", (centre[0], centre[1], 20000.0), (0.0, 0.0, 0.0), scale)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=OUT, help="folder for the PNGs (default: docs/images)")
    parser.add_argument("--quick", action="store_true", help="a quarter of the samples")
    parser.add_argument(
        "--z-scale", type=float, default=demo.DEFAULT_Z_SCALE, help="display-only vertical exaggeration of the islands"
    )
    args = parser.parse_args(argv)
    samples = (lambda n: max(2, n // 4)) if args.quick else (lambda n: n)
    os.makedirs(args.out, exist_ok=True)
    timings = []

    def done(path, started):
        seconds = time.perf_counter() - started
        timings.append((os.path.basename(path), seconds))
        size = os.path.getsize(path)
        print(f"{path}  ({seconds:.1f} s, {size // 1024} KB)", flush=True)
        if size > MAX_BYTES:
            print(f"render_docs: warning: {path} is over {MAX_BYTES // 1024} KB", file=sys.stderr)

    demo.reset_file()
    addon = demo.register_addon()
    try:
        scene = bpy.context.scene
        if bpy.ops.atoll.new_island_sketch() != {"FINISHED"}:
            raise RuntimeError("New Island Sketch failed")
        sketch_object = bpy.context.active_object
        demo.colour_management(scene)
        scene.view_settings.exposure = 0.0
        flat_world(scene, SKETCH_BACKGROUND)
        sketch_object.hide_render = True

        started = time.perf_counter()
        done(render_sketch_top(sketch_object, os.path.join(args.out, "sketch_top.png"), 540, samples(24)), started)
        started = time.perf_counter()
        done(render_sketch_profile(sketch_object, os.path.join(args.out, "sketch_profile.png"), 960, 400, samples(24)), started)

        # the demo island, staged as render_demo.py does
        started = time.perf_counter()
        island = island_from_sketch(sketch_object, args.z_scale, resolution=RESOLUTION)
        sketch_object.hide_viewport = True
        demo.stage(island, 800, 450, args.z_scale)
        demo_camera = scene.camera
        done(demo.render(os.path.join(args.out, "island_render.png"), samples(32)), started)

        # subsidence: one camera (framed on the tallest island, λ = 0) for the three
        started = time.perf_counter()
        island = island_from_sketch(sketch_object, args.z_scale, subsidence=0.0)
        centre, points = demo.reef_frame(island)
        _size(scene, 480, 270)
        demo.add_camera(scene, centre, points, name="Docs Subsidence")
        for value, name in ((0.0, "subsidence_0.png"), (0.5, "subsidence_50.png"), (0.9, "subsidence_90.png")):
            island_from_sketch(sketch_object, args.z_scale, subsidence=value)
            done(demo.render(os.path.join(args.out, name), samples(24)), started)
            started = time.perf_counter()

        # island presets: Darwin's three stages, drawn into the sketch, with the same camera
        sidebar = bpy.context.scene.atoll
        kept = {name: getattr(sidebar, name) for name in ("subsidence", "lagoon_depth", "back_reef_depth")}
        for name in ("fringing_reef", "barrier_reef", "atoll"):
            if bpy.ops.atoll.apply_island_preset(preset=name) != {"FINISHED"}:
                raise RuntimeError(f"Island preset {name} failed")
            island_from_sketch(sketch_object, args.z_scale)
            done(demo.render(os.path.join(args.out, f"preset_{name}.png"), samples(24)), started)
            started = time.perf_counter()
        for name, value in kept.items():
            setattr(sidebar, name, value)

        # wind: the default scene through the API, without and with its wind strokes
        from addon import engine

        atoll = engine.get()
        base = atoll.default_scene()
        base["island"]["grid"]["resolution"] = [RESOLUTION, RESOLUTION]
        calm = dict(base, island=dict(base["island"], wind=[]))
        island = island_from_scene(calm, args.z_scale)
        _remove([demo_camera, scene.camera])
        top_view(scene, island, 540)
        done(demo.render(os.path.join(args.out, "wind_off.png"), samples(24)), started)
        started = time.perf_counter()
        island = island_from_scene(base, args.z_scale)
        above = float(np.max(np.asarray(base["island"]["profile"]["points"])[:, 1])) * args.z_scale + 100.0
        strokes = [
            (np.column_stack([np.asarray(w["points"], dtype=np.float64), np.full(len(w["points"]), above)]), False)
            for w in base["island"]["wind"]
        ]
        camera = scene.camera
        curve_object(
            "Wind strokes", strokes, STROKE_PIXELS * 0.6 * camera.data.ortho_scale / 540, (0.95, 0.97, 1.0), scene.collection
        )
        done(demo.render(os.path.join(args.out, "wind_on.png"), samples(24)), started)
    finally:
        addon.unregister()
    total = sum(seconds for _, seconds in timings)
    print(f"rendered {len(timings)} pictures in {total:.0f} s")
    return 0


if __name__ == "__main__":
    demo.run_script(main, "render_docs")
