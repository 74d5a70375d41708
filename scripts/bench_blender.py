"""Blender round trip: grease-pencil strokes -> engine -> mesh with attributes, material and
water in the scene, through the real operator. Prints the median of 7 runs per resolution.

    PYTHONPATH=build/python .venv/bin/python scripts/bench_blender.py [--resolutions 256 512 1024]
"""

import argparse
import os
import statistics
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

import bpy  # noqa: E402

import addon  # noqa: E402


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--resolutions", type=int, nargs="+", default=[256, 512, 1024])
    parser.add_argument("--runs", type=int, default=7)
    args = parser.parse_args()
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    addon.register()
    assert bpy.ops.atoll.new_island_sketch() == {"FINISHED"}
    sketch = bpy.context.active_object
    for resolution in args.resolutions:
        bpy.context.scene.atoll.resolution = resolution
        times = []
        for _ in range(args.runs + 1):  # the first run warms caches and creates the objects
            bpy.context.view_layer.objects.active = sketch
            t0 = time.perf_counter()
            assert bpy.ops.atoll.island_from_sketch() == {"FINISHED"}
            times.append(time.perf_counter() - t0)
        mesh = bpy.data.objects["Atoll Island"].data
        assert len(mesh.vertices) == resolution * resolution
        print(
            f"round trip {resolution}x{resolution}: median {1000 * statistics.median(times[1:]):.1f} ms "
            f"(min {1000 * min(times[1:]):.1f}, {args.runs} runs, {len(mesh.attributes)} attributes)"
        )
    addon.unregister()


if __name__ == "__main__":
    main()
    sys.stdout.flush()
    os._exit(0)  # bpy's interpreter teardown can hang or crash; the results are printed
