"""`make extension` builds a zip that Blender installs and runs: manifest, add-on, wheel with the
native module and its libraries; installed into a scratch Blender user folder, the add-on
registers, finds the engine from its wheel (not from the build tree) and builds an island."""

import os
import re
import subprocess
import sys
import tomllib
import zipfile

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

INSTALL = r"""
import sys, bpy
zip_path = sys.argv[1]
assert bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True) == {"FINISHED"}
assert "bl_ext.user_default.atoll" in bpy.context.preferences.addons.keys()
import atoll
print("ENGINE", atoll.__file__)
bpy.ops.atoll.new_island_sketch()
props = bpy.context.scene.atoll
props.resolution = 48
assert bpy.ops.atoll.island_from_sketch() == {"FINISHED"}
island = bpy.data.objects["Atoll Island"]
print("VERTICES", len(island.data.vertices))
scene = atoll.default_scene()
scene["island"]["grid"]["resolution"] = [32, 32]
print("EXPOSURE", float(atoll.sky_exposure(atoll.generate_island(scene), rays=4).mean()))
"""


@pytest.fixture(scope="module")
def extension(tmp_path_factory):
    out = tmp_path_factory.mktemp("dist")
    run = subprocess.run(
        [sys.executable, os.path.join(ROOT, "scripts", "build_extension.py"), "--out", str(out)], capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    return run.stdout.strip().splitlines()[-1]


def test_zip_layout_and_manifest(extension):
    with zipfile.ZipFile(extension) as z:
        names = z.namelist()
        manifest = tomllib.loads(z.read("blender_manifest.toml").decode())
        assert "__init__.py" in names and "ui/ops.py" in names
        wheel = manifest["wheels"][0].removeprefix("./")
        assert wheel in names
        assert manifest["schema_version"] == "1.0.0" and manifest["id"] == "atoll" and manifest["type"] == "add-on"
        assert not manifest["tagline"].endswith((".", "!", "?"))
        assert manifest["blender_version_min"] <= "4.5.0"
        with z.open(wheel) as w, zipfile.ZipFile(w) as wz:
            inside = wz.namelist()
    assert any(n.startswith("atoll/_atoll") and n.endswith(".so") for n in inside)
    assert "atoll/lib/libembree3.so.3" in inside
    # OpenVDB 10, bundled by auditwheel under a renamed soname that cannot meet Blender's OpenVDB 12
    assert any(re.fullmatch(r"atoll\.libs/libopenvdb-[0-9a-f]+\.so\.10\..*", n) for n in inside)
    assert not any("libtbb" in n for n in inside)  # Blender's own TBB is shared


def test_blender_installs_and_runs_the_extension(extension, tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "LD_LIBRARY_PATH")}
    env["BLENDER_USER_RESOURCES"] = str(tmp_path / "blender-user")
    run = subprocess.run(
        [sys.executable, "-c", INSTALL, extension], capture_output=True, text=True, env=env, cwd=str(tmp_path), timeout=600
    )
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-3000:]
    engine = [ln for ln in run.stdout.splitlines() if ln.startswith("ENGINE")][0]
    assert str(tmp_path / "blender-user") in engine
    assert "VERTICES 2304" in run.stdout
    assert "EXPOSURE" in run.stdout  # Embree from the wheel, inside Blender
