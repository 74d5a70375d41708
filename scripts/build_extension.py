"""Builds the installable Blender extension: dist/atoll-<version>-linux-x64.zip, and its wheel.

1. scikit-build-core builds the `atoll` wheel from pyproject.toml (`python -m build --wheel`,
   incremental in build-wheel/): the package, the native module `_atoll`, the Embree 3 library it
   opens at run time (atoll/lib/) and the `atoll` CLI.
2. auditwheel repairs it: it bundles every other shared library that is not part of the manylinux
   platform into atoll.libs/ under a unique name (OpenVDB 10, OpenEXR, Blosc, ...), so Blender's
   own copies (OpenVDB 12, ...) can never be picked up instead, and tags the wheel with the
   manylinux (glibc) level it needs. TBB is excluded: Blender ships libtbb.so.12 and the engine
   must share that one (two TBB runtimes in one process clash); outside Blender it comes from
   the system (docs/install.md).
3. The zip holds blender_manifest.toml and the add-on at its root and the wheel in wheels/.

blender_manifest.toml names the wheel (version, Python and platform tags); this script checks
that the version agrees with CMakeLists.txt and python/atoll/__init__.py, repairs to the platform
tag the manifest names, and fails with an explanation if any of them disagree.

Run: python scripts/build_extension.py [--out dist] [--wheel path/to/atoll-*.whl]
(--wheel packs an existing wheel, raw or repaired, instead of building one).
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import tomllib
import zipfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Shared with Blender's process (Blender ships its own): never bundled into the wheel.
EXCLUDE = ["libtbb.so.12"]
WHEEL_NAME = re.compile(r"^(?P<name>[^-]+)-(?P<version>[^-]+)-(?P<python>[^-]+)-(?P<abi>[^-]+)-(?P<platform>[^-]+)\.whl$")


def log(*args):
    print("atoll extension:", *args, file=sys.stderr, flush=True)


def versions():
    """The version as each place that states it says it."""
    with open(os.path.join(ROOT, "CMakeLists.txt"), encoding="utf-8") as f:
        cmake = re.search(r"project\(atoll\s+VERSION\s+([0-9]+\.[0-9]+\.[0-9]+)", f.read())
    with open(os.path.join(ROOT, "python", "atoll", "__init__.py"), encoding="utf-8") as f:
        package = re.search(r"^__version__\s*=\s*[\"']([^\"']+)[\"']", f.read(), re.MULTILINE)
    with open(os.path.join(ROOT, "blender_manifest.toml"), "rb") as f:
        manifest = tomllib.load(f)
    wheels = [os.path.basename(w) for w in manifest.get("wheels", [])]
    found = {
        "CMakeLists.txt project(atoll VERSION)": cmake.group(1) if cmake else None,
        "python/atoll/__init__.py __version__": package.group(1) if package else None,
        "blender_manifest.toml version": manifest.get("version"),
    }
    for w in wheels:
        m = WHEEL_NAME.match(w)
        found[f"blender_manifest.toml wheel {w}"] = m.group("version") if m else None
    return found, manifest


def build_raw_wheel(out_dir):
    env = dict(os.environ)
    env.setdefault("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 2))
    log("building the wheel with scikit-build-core (incremental in build-wheel/)")
    subprocess.run([sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", out_dir, ROOT],
                   check=True, env=env, stdout=sys.stderr)
    wheels = [n for n in os.listdir(out_dir) if n.endswith(".whl")]
    if len(wheels) != 1:
        raise SystemExit(f"expected one wheel in {out_dir}, found {wheels}")
    return os.path.join(out_dir, wheels[0])


def repair(raw, platform, out_dir):
    cmd = [sys.executable, "-m", "auditwheel", "repair", "--plat", platform, "--only-plat", "-w", out_dir]
    for soname in EXCLUDE:
        cmd += ["--exclude", soname]
    log("repairing:", " ".join(cmd[1:] + [os.path.basename(raw)]))
    # auditwheel needs patchelf >= 0.14.5: the PyPI one, installed beside this Python (scripts/setup.sh).
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    run = subprocess.run(cmd + [raw], capture_output=True, text=True, env=env)
    sys.stderr.write(run.stdout + run.stderr)
    if run.returncode != 0:
        raise SystemExit(
            f"auditwheel could not repair {os.path.basename(raw)} to {platform} (the platform tag "
            "blender_manifest.toml names). If the build machine's glibc is newer, the wheel needs a "
            "newer manylinux tag: update the manifest's wheels and docs/install.md together.")
    wheels = [n for n in os.listdir(out_dir) if n.endswith(".whl")]
    if len(wheels) != 1:
        raise SystemExit(f"expected one repaired wheel in {out_dir}, found {wheels}")
    return os.path.join(out_dir, wheels[0])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join(ROOT, "dist"))
    parser.add_argument("--wheel", help="pack this wheel (raw wheels are repaired first) instead of building one")
    args = parser.parse_args()

    found, manifest = versions()
    if len(set(found.values())) != 1 or None in found.values():
        raise SystemExit("the version must agree everywhere it is stated:\n" +
                         "\n".join(f"  {k}: {v}" for k, v in found.items()))
    version = manifest["version"]
    listed = [os.path.basename(w) for w in manifest.get("wheels", [])]
    if len(listed) != 1:
        raise SystemExit(f"blender_manifest.toml must list exactly one wheel, found {listed}")
    expected = WHEEL_NAME.match(listed[0])
    running = f"cp{sys.version_info[0]}{sys.version_info[1]}"
    if expected.group("python") != running and not args.wheel:
        raise SystemExit(f"blender_manifest.toml lists a {expected.group('python')} wheel, but this Python is "
                         f"{running}: run with the project's .venv (Python 3.11, Blender's Python)")

    os.makedirs(args.out, exist_ok=True)
    scratch = tempfile.mkdtemp(prefix="atoll-wheel-")
    try:
        raw = args.wheel or build_raw_wheel(os.path.join(scratch, "raw"))
        if WHEEL_NAME.match(os.path.basename(raw)).group("platform").startswith("linux_"):
            os.makedirs(os.path.join(scratch, "repaired"))
            wheel = repair(raw, expected.group("platform"), os.path.join(scratch, "repaired"))
        else:
            wheel = raw
        if os.path.basename(wheel) != listed[0]:
            raise SystemExit(f"blender_manifest.toml lists the wheel {listed[0]}, but the build made "
                             f"{os.path.basename(wheel)}")
        final_wheel = os.path.join(args.out, listed[0])
        if os.path.abspath(wheel) != os.path.abspath(final_wheel):
            shutil.copy2(wheel, final_wheel)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)

    archive = os.path.join(args.out, f"atoll-{version}-linux-x64.zip")
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(os.path.join(ROOT, "blender_manifest.toml"), "blender_manifest.toml")
        addon = os.path.join(ROOT, "addon")
        for dirpath, dirs, names in os.walk(addon):
            dirs[:] = sorted(d for d in dirs if d != "__pycache__")
            for name in sorted(names):
                if name.endswith(".pyc"):
                    continue
                full = os.path.join(dirpath, name)
                z.write(full, os.path.relpath(full, addon))
        # Stored, not deflated: a wheel is a zip already.
        z.write(final_wheel, "wheels/" + listed[0], compress_type=zipfile.ZIP_STORED)
    log("wheel", final_wheel)
    print(archive)
    return 0


if __name__ == "__main__":
    sys.exit(main())
