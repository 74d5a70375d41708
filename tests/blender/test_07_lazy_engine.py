"""Registering the add-on loads no native code: `atoll._atoll` is loaded when a job first runs.
Checked in a fresh Blender (bpy) process, since this one has long loaded the engine."""

import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

SCRIPT = r"""
import sys
import bpy
import addon
from addon.ui import panel
from gp_tools import LayoutRecorder

native = "atoll._atoll"
addon.register()
assert native not in sys.modules, "registering loaded the engine"
# the sidebar draws and the buttons poll without it too
bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
for cls in panel.CLASSES:
    cls.draw(type("FakePanel", (), {"layout": LayoutRecorder([]), "section": getattr(cls, "section", "")})(),
             bpy.context)
for op in (bpy.ops.atoll.new_island_sketch, bpy.ops.atoll.island_from_sketch, bpy.ops.atoll.erode,
           bpy.ops.atoll.export_island, bpy.ops.atoll.add_currents_layer):
    op.poll()
print("REGISTERED", native in sys.modules)
assert bpy.ops.atoll.new_island_sketch() == {'FINISHED'}
assert bpy.ops.atoll.island_from_sketch(resolution=24) == {'FINISHED'}
print("AFTER A JOB", native in sys.modules, len(bpy.data.objects["Atoll Island"].data.vertices))
sys.stdout.flush()
import os
os._exit(0)
"""


def test_registering_loads_no_native_code_and_a_job_loads_it(atoll):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    engine_root = os.path.dirname(os.path.dirname(atoll.__file__))
    env["PYTHONPATH"] = os.pathsep.join([ROOT, os.path.join(ROOT, "tests", "blender"), engine_root])
    run = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env, cwd=ROOT, timeout=300)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-3000:]
    assert "REGISTERED False" in run.stdout
    assert "AFTER A JOB True 576" in run.stdout
