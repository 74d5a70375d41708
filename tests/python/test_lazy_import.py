"""`import atoll` loads no native code: the plain-data modules work without the engine, and the
engine's names load it on first use (PEP 562)."""

import os
import subprocess
import sys

import atoll

SCRIPT = r"""
import sys
import atoll
from atoll import erosion_mesh, erosion_spec, files, jobs, mesh_grid, sketch, worker  # plain Python
assert not atoll.native_loaded(), sorted(m for m in sys.modules if m.startswith("atoll"))
assert "generate_island" in atoll.__all__ and "sample_mesh_heights" in dir(atoll)
scene = sketch.scene_from_sketch(
    {"rings": [], "profile": [[0.0, 1.0], [5.0, 0.0]], "wind": []}, {"seed": 3},
    {"seed": 0, "island": {"center": [0.0, 0.0], "wind": []}})
assert scene["seed"] == 3 and erosion_spec.merge_patch({"a": 1, "b": 2}, {"b": None}) == {"a": 1}
print("PLAIN", atoll.native_loaded())
limits = atoll.LIMITS
print("LOADED", atoll.native_loaded(), "atoll._atoll" in sys.modules)
"""


def test_import_loads_no_native_code_until_a_name_needs_it():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.path.dirname(os.path.dirname(atoll.__file__))
    run = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env, timeout=120)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "PLAIN False" in run.stdout
    assert "LOADED True True" in run.stdout


def test_the_sketch_layers_are_the_engines_rings():
    assert atoll.sketch.RING_LAYERS == atoll.RING_REGIONS


def test_scene_parameters_invert_apply_parameters():
    scene = atoll.default_scene()
    values = atoll.sketch.scene_parameters(scene)
    assert values["subsidence"] == scene["island"]["subsidence"]
    changed = {**values, "subsidence": 0.55, "resistance_reef": 0.25, "use_corals": False, "wind_width": 42.0}
    again = atoll.sketch.scene_parameters(atoll.sketch.apply_parameters(atoll.default_scene(), changed))
    assert {k: again[k] for k in changed} == changed
