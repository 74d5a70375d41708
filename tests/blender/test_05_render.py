"""The demo render (scripts/render_demo.py) works headless and draws a picture."""

import json
import math
import os
import subprocess
import sys

import bpy
import numpy as np
from mathutils import Vector

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_demo_renders_a_tiny_cycles_image(tmp_path):
    out = tmp_path / "island.png"
    run = subprocess.run(
        [
            sys.executable,
            os.path.join(ROOT, "scripts", "render_demo.py"),
            "--out",
            str(out),
            "--resolution",
            "48",
            "--samples",
            "2",
            "--width",
            "64",
            "--height",
            "36",
            "--no-denoise",
        ],
        capture_output=True,
        text=True,
        timeout=240,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert run.stdout.strip().splitlines()[-1] == str(out)
    assert out.exists() and out.stat().st_size > 0

    image = bpy.data.images.load(str(out))
    assert tuple(image.size) == (64, 36)
    pixels = np.array(image.pixels[:], dtype=np.float32).reshape(36, 64, -1)[..., :3]
    assert pixels.std() > 0.02, "the render is uniform"
    # sky at the top, island and sea below: the picture has distinct colours in it
    assert len(np.unique(np.round(pixels.reshape(-1, 3), 2), axis=0)) > 20


def test_demo_sketches_a_scene_file(tmp_path, atoll):
    sys.path.insert(0, os.path.join(ROOT, "scripts"))
    try:
        import render_demo
    finally:
        sys.path.remove(os.path.join(ROOT, "scripts"))
    scene = atoll.default_scene()
    scene["island"]["water_level"] = 2.0
    scene["island"]["subsidence"] = 0.6
    scene["island"]["rings"] = [dict(r, points=[[0.8 * x, 0.8 * y] for x, y in r["points"]]) for r in scene["island"]["rings"]]
    path = tmp_path / "scene.json"
    atoll.save_scene(scene, str(path))

    island = render_demo.build_island(str(path), resolution=32)
    stored = json.loads(island["atoll_scene"])["island"]
    assert stored["water_level"] == 2.0 and stored["subsidence"] == 0.6
    np.testing.assert_allclose(stored["rings"][4]["points"], scene["island"]["rings"][4]["points"], atol=1e-3)
    assert len(island.data.vertices) == 32 * 32
    assert bpy.data.objects["Atoll Sketch"].hide_render


def _render_demo():
    sys.path.insert(0, os.path.join(ROOT, "scripts"))
    try:
        import render_demo
    finally:
        sys.path.remove(os.path.join(ROOT, "scripts"))
    return render_demo


def test_z_scale_is_display_only_and_the_camera_frames_the_reef(atoll):
    from bpy_extras.object_utils import world_to_camera_view

    render_demo = _render_demo()
    island = render_demo.build_island(resolution=32)
    heights = np.zeros(len(island.data.vertices), dtype=np.float32)
    island.data.attributes["height"].data.foreach_get("value", heights)
    z_before = np.array([v.co.z for v in island.data.vertices])
    render_demo.stage(island, 96, 54, z_scale=2.5)
    assert tuple(island.scale) == (1.0, 1.0, 2.5)
    assert bpy.data.objects["Atoll Water"].scale.z == 2.5
    # the data keep the engine's heights
    np.testing.assert_array_equal(np.array([v.co.z for v in island.data.vertices]), z_before)
    after = np.zeros_like(heights)
    island.data.attributes["height"].data.foreach_get("value", after)
    np.testing.assert_array_equal(after, heights)
    # the water column is thinned as much as it is stretched
    from addon import scene_build

    absorption = bpy.data.objects["Atoll Water"].active_material.node_tree.nodes["Water Absorption"]
    sigma = (1.0 - np.array(absorption.inputs["Color"].default_value[:3])) * absorption.inputs["Density"].default_value
    np.testing.assert_allclose(sigma * 2.5, scene_build.WATER_ABSORPTION, rtol=1e-5)

    scene = bpy.context.scene
    camera = scene.camera
    view = camera.matrix_world.to_3x3() @ Vector((0.0, 0.0, -1.0))
    assert view.x < 0 and view.y > 0, "the camera looks from the south-east"
    assert 30.0 <= math.degrees(math.asin(-view.z)) <= 40.0
    reef = np.asarray(json.loads(island["atoll_scene"])["island"]["rings"][3]["points"])
    for x, y in reef:
        u, v, depth = world_to_camera_view(scene, camera, Vector((x, y, 0.0)))
        assert 0.0 < u < 1.0 and 0.0 < v < 1.0 and depth > 0.0
    sun = bpy.data.objects["Atoll Sun"]
    light = sun.matrix_world.to_3x3() @ Vector((0.0, 0.0, -1.0))
    assert abs(math.degrees(math.asin(-light.z)) - 35.0) < 1.0
    assert sun.data.angle > math.radians(1.0), "soft shadows"
    assert scene.world is not None and scene.world.node_tree.nodes["Background"].inputs["Color"].is_linked
