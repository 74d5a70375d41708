"""Render the Atoll demo picture with Cycles on the CPU (the image in the docs).

    .venv/bin/python scripts/render_demo.py --out output/island_render.png \
        [--scene file.json] [--resolution 256] [--samples 16] [--width 960 --height 540] \
        [--z-scale 3] [--no-denoise]

Starts from an empty file, registers the add-on from this checkout, draws the
default sketch (or the rings/profile/wind of --scene) with New Island Sketch,
generates the island with Island from Sketch, hides the sketch, and stages it: a
camera 35° above the horizon looking at the island from the south-east and framing
the whole reef, a sun 35° high with soft shadows, a physical sky (Nishita, or
Blender 5's multiple-scattering sky; a gradient if neither exists). Renders and
prints the PNG's path.

--z-scale is display only: it sets the Z scale of the island and water objects (the
reef is a few metres deep over kilometres, so it reads better exaggerated); the mesh,
its attributes and the stored scene keep the engine's heights.
"""

import argparse
import json
import math
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
for _path in (ROOT, os.path.join(ROOT, "build", "python")):
    if _path not in sys.path:
        sys.path.insert(0, _path)

import bpy  # noqa: E402  (bpy before anything that may load native code)
import numpy as np  # noqa: E402
from mathutils import Vector  # noqa: E402

CAMERA_ELEVATION_DEG = 35.0
CAMERA_AZIMUTH_DEG = -45.0  # direction from the island to the camera: south-east (+X east, +Y north)
CAMERA_LENS_MM = 40.0
SUN_ELEVATION_DEG = 35.0
SUN_AZIMUTH_DEG = -150.0  # direction from the island to the sun: south-south-west (side light)
SUN_ANGLE_DEG = 4.0  # apparent size of the sun: soft shadow edges
SUN_STRENGTH = 4.0
SKY_STRENGTH = 0.25
FRAME_MARGIN = 1.2  # the framed radius, in reef-ring radii
DEFAULT_Z_SCALE = 3.0
EXPOSURE = 0.35  # stops, with the Standard view transform


def reset_file():
    """An empty file with factory settings."""
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)


def register_addon():
    """Register the add-on from this checkout (imported as the package `addon`)."""
    import addon

    addon.register()
    return addon


def build_island(scene_file=None, resolution=256):
    """Sketch and generate the island through the add-on's operators; returns the island object."""
    from addon import engine, scene_build, sketch
    from addon.ui import props

    if bpy.ops.atoll.new_island_sketch() != {"FINISHED"}:
        raise RuntimeError("New Island Sketch failed")
    sketch_object = bpy.context.active_object
    settings = bpy.context.scene.atoll
    if scene_file:
        with open(scene_file, encoding="utf-8") as stream:
            scene = json.load(stream)
        strokes = engine.get().sketch.sketch_strokes(scene)
        for index, layer in enumerate(sketch_object.data.layers):
            radius_attribute = layer.frames[0].drawing.attributes.get("radius")
            radius = radius_attribute.data[0].value if radius_attribute and len(radius_attribute.data) else 1.0
            sketch.write_layer_strokes(layer.frames[0].drawing, strokes.get(layer.name, []), radius, index)
        for name, value in props.scene_defaults(scene).items():
            setattr(settings, name, value)
    settings.resolution = resolution
    if bpy.ops.atoll.island_from_sketch() != {"FINISHED"}:
        raise RuntimeError("Island from Sketch failed")
    sketch_object.hide_viewport = True
    sketch_object.hide_render = True
    return bpy.data.objects[scene_build.ISLAND_NAME]


def _direction(elevation_deg, azimuth_deg):
    elevation, azimuth = math.radians(elevation_deg), math.radians(azimuth_deg)
    return Vector((math.cos(elevation) * math.cos(azimuth), math.cos(elevation) * math.sin(azimuth), math.sin(elevation)))


def set_z_scale(island, z_scale):
    """Display-only vertical exaggeration: scales the island and water objects, not the data."""
    from addon import scene_build

    island.scale.z = z_scale
    water = bpy.data.objects.get(scene_build.WATER_NAME)
    if water is not None:
        water.scale.z = z_scale
        if water.active_material is not None:
            scene_build.set_water_vertical_scale(water.active_material, z_scale)
    bpy.context.view_layer.update()


def reef_frame(island):
    """(centre, points to frame) in world space: the reef ring widened by FRAME_MARGIN,
    and the island's summit."""
    from addon import engine, scene_build

    scene = scene_build.stored_scene(island)
    cx, cy = engine.get().sketch.scene_centre(scene)
    rings = {ring["region"]: np.asarray(ring["points"], dtype=np.float64) for ring in scene["island"]["rings"]}
    reef = rings.get("reef", next(iter(rings.values())))
    around = np.array([cx, cy]) + FRAME_MARGIN * (reef - [cx, cy])
    level = float(scene["island"].get("water_level", 0.0)) * island.scale.z
    points = [Vector((x, y, level)) for x, y in around]
    heights = np.zeros(len(island.data.vertices), dtype=np.float32)
    island.data.attributes["height"].data.foreach_get("value", heights)
    points.append(island.matrix_world @ Vector((cx, cy, float(heights.max()) if heights.size else 0.0)))
    return Vector((cx, cy, level)), points


def add_camera(
    scene,
    centre,
    points,
    elevation_deg=CAMERA_ELEVATION_DEG,
    azimuth_deg=CAMERA_AZIMUTH_DEG,
    lens=CAMERA_LENS_MM,
    name="Atoll Camera",
):
    """A perspective camera looking down from (elevation, azimuth) towards *centre*, placed
    so that every one of *points* is in the picture."""
    data = bpy.data.cameras.new(name)
    data.lens = lens
    data.sensor_fit = "AUTO"
    camera = bpy.data.objects.new(name, data)
    scene.collection.objects.link(camera)
    scene.camera = camera
    direction = _direction(elevation_deg, azimuth_deg)
    camera.rotation_euler = (-direction).to_track_quat("-Z", "Y").to_euler()
    bpy.context.view_layer.update()
    # camera_fit_coords: where the camera, so turned, just sees all points; then 5 % farther back
    flat = [c for p in points for c in p]
    location, _ = camera.camera_fit_coords(bpy.context.evaluated_depsgraph_get(), flat)
    distance = (Vector(location) - centre).length
    camera.location = Vector(location) + 0.05 * distance * direction
    bpy.context.view_layer.update()
    spread = max((p - centre).length for p in points)
    data.clip_start = max(distance * 1e-3, 0.1)
    data.clip_end = distance * 4.0 + 4.0 * spread
    return camera


def add_sun(scene, elevation_deg=SUN_ELEVATION_DEG, azimuth_deg=SUN_AZIMUTH_DEG, strength=SUN_STRENGTH, angle_deg=SUN_ANGLE_DEG):
    data = bpy.data.lights.new("Atoll Sun", "SUN")
    data.energy = strength
    data.angle = math.radians(angle_deg)
    sun = bpy.data.objects.new("Atoll Sun", data)
    sun.rotation_euler = (-_direction(elevation_deg, azimuth_deg)).to_track_quat("-Z", "Y").to_euler()
    scene.collection.objects.link(sun)
    return sun


def _sky_type(node):
    """The physical sky model this Blender has: NISHITA (4.x) or MULTIPLE_SCATTERING (5.0)."""
    kinds = [item.identifier for item in node.bl_rna.properties["sky_type"].enum_items]
    for kind in ("NISHITA", "MULTIPLE_SCATTERING", "SINGLE_SCATTERING"):
        if kind in kinds:
            return kind
    return None


def add_sky(scene, sun_elevation_deg=SUN_ELEVATION_DEG, sun_azimuth_deg=SUN_AZIMUTH_DEG, strength=SKY_STRENGTH):
    """A physical sky lit by the sun's position (no sun disc: the sun lamp is the sun),
    or a horizon-to-zenith gradient where no physical sky model exists."""
    world = bpy.data.worlds.new("Atoll Sky")
    if world.node_tree is None:
        world.use_nodes = True
    tree = world.node_tree
    tree.nodes.clear()
    output = tree.nodes.new("ShaderNodeOutputWorld")
    background = tree.nodes.new("ShaderNodeBackground")
    background.inputs["Strength"].default_value = strength
    tree.links.new(background.outputs["Background"], output.inputs["Surface"])
    sky = tree.nodes.new("ShaderNodeTexSky")
    kind = _sky_type(sky)
    if kind is not None:
        sky.sky_type = kind
        sky.sun_disc = False
        sky.sun_elevation = math.radians(sun_elevation_deg)
        # Cycles puts the sky's sun at azimuth sun_rotation + 90° (counter-clockwise from +X)
        sky.sun_rotation = math.radians(sun_azimuth_deg - 90.0) % (2.0 * math.pi)
        sky.altitude = 0.0
        tree.links.new(sky.outputs["Color"], background.inputs["Color"])
    else:
        tree.nodes.remove(sky)
        coordinates = tree.nodes.new("ShaderNodeTexCoord")
        separate = tree.nodes.new("ShaderNodeSeparateXYZ")
        ramp = tree.nodes.new("ShaderNodeValToRGB")
        tree.links.new(coordinates.outputs["Generated"], separate.inputs["Vector"])
        tree.links.new(separate.outputs["Z"], ramp.inputs["Fac"])
        ramp.color_ramp.elements[0].position = 0.5
        ramp.color_ramp.elements[0].color = (0.75, 0.85, 0.95, 1.0)
        ramp.color_ramp.elements[1].color = (0.18, 0.38, 0.85, 1.0)
        background.inputs["Strength"].default_value = 1.0
        tree.links.new(ramp.outputs["Color"], background.inputs["Color"])
    scene.world = world
    return world


def colour_management(scene):
    scene.view_settings.view_transform = "Standard"  # keeps the lagoon's turquoise saturated
    scene.view_settings.look = "None"
    scene.view_settings.exposure = EXPOSURE


def stage(island, width, height, z_scale=DEFAULT_Z_SCALE):
    """Camera, sun, sky and picture size for the demo island (see the module docstring)."""
    scene = bpy.context.scene
    set_z_scale(island, z_scale)
    centre, points = reef_frame(island)
    scene.render.resolution_x = width
    scene.render.resolution_y = height
    scene.render.resolution_percentage = 100
    add_camera(scene, centre, points)
    add_sun(scene)
    add_sky(scene)
    colour_management(scene)
    bpy.context.view_layer.update()


def render(out, samples=16, denoise=True):
    """Render the current scene with Cycles on the CPU into the PNG *out*; returns its absolute path."""
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    cycles = scene.cycles
    cycles.device = "CPU"
    cycles.samples = samples
    cycles.use_adaptive_sampling = False
    cycles.max_bounces = 4
    cycles.diffuse_bounces = 1
    cycles.glossy_bounces = 1
    cycles.transmission_bounces = 3
    cycles.volume_bounces = 0
    cycles.transparent_max_bounces = 8
    # the seabed is lit through the water by shadow rays (the surface is transparent to
    # them): refracted caustic paths would only add noise
    cycles.caustics_reflective = False
    cycles.caustics_refractive = False
    try:
        import _cycles

        denoise = denoise and bool(getattr(_cycles, "with_openimagedenoise", False))
    except ImportError:
        denoise = False
    cycles.use_denoising = denoise
    if denoise:
        cycles.denoiser = "OPENIMAGEDENOISE"
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.image_settings.color_depth = "8"
    scene.render.image_settings.compression = 100
    scene.render.dither_intensity = 0.0  # dither noise would double the PNG's size
    path = os.path.abspath(out)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    scene.render.filepath = path
    try:
        bpy.ops.render.render(write_still=True)
    except RuntimeError:
        if not denoise:
            raise
        cycles.use_denoising = False  # OIDN unavailable headless: render noisy
        bpy.ops.render.render(write_still=True)
    if not os.path.exists(path):
        raise RuntimeError(f"Cycles wrote no image to {path}")
    return path


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--out",
        default=os.path.join(ROOT, "output", "island_render.png"),
        help="PNG to write (default: output/island_render.png)",
    )
    parser.add_argument("--scene", help="atoll scene file (JSON) to sketch instead of the default island")
    parser.add_argument("--resolution", type=int, default=256, help="height-field samples per side")
    parser.add_argument("--samples", type=int, default=16, help="Cycles samples per pixel")
    parser.add_argument("--width", type=int, default=960)
    parser.add_argument("--height", type=int, default=540)
    parser.add_argument(
        "--z-scale",
        type=float,
        default=DEFAULT_Z_SCALE,
        help="display-only vertical exaggeration: the Z scale of the island and water "
        f"objects, not of the data (default {DEFAULT_Z_SCALE:g})",
    )
    parser.add_argument("--no-denoise", action="store_true", help="skip OpenImageDenoise")
    args = parser.parse_args(argv)

    reset_file()
    addon = register_addon()
    try:
        island = build_island(args.scene, args.resolution)
        stage(island, args.width, args.height, args.z_scale)
        path = render(args.out, args.samples, denoise=not args.no_denoise)
    finally:
        addon.unregister()
    print(path)
    return 0


def run_script(entry, name):
    """Runs a bpy script's main() and exits with its status, skipping bpy's teardown (which may
    hang or crash in the bpy module): the status is the script's."""
    try:
        status = entry()
    except Exception as error:  # report, then leave without bpy's teardown
        import traceback

        traceback.print_exc()
        print(f"{name}: {error}", file=sys.stderr)
        status = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)


if __name__ == "__main__":
    run_script(main, "render_demo")
