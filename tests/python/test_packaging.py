"""Packaging: one version everywhere, the Blender manifest's range, the engine loader's message for a
Blender whose Python does not match, and the shipped wheel itself against what docs/install.md says
it needs from the system (glibc level = its manylinux tag, the system libraries it may load, TBB
shared with Blender, OpenVDB 10 bundled).

The wheel checks read the extension zip that `make extension` writes (dist/atoll-<v>-linux-x64.zip,
or $ATOLL_DIST). Without one they skip: building the wheel is a second native build (build-wheel/),
too slow for the default test command. ATOLL_BUILD_WHEEL=1 makes this file build it first (a few
minutes the first time, seconds once build-wheel/ exists)."""

import importlib.util
import os
import re
import shutil
import stat
import subprocess
import sys
import tomllib
import zipfile

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
WHEEL_NAME = re.compile(r"^(?P<name>[^-]+)-(?P<version>[^-]+)-(?P<python>[^-]+)-(?P<abi>[^-]+)-(?P<platform>[^-]+)\.whl$")


def read(*parts):
    with open(os.path.join(ROOT, *parts), encoding="utf-8") as f:
        return f.read()


def manifest():
    return tomllib.loads(read("blender_manifest.toml"))


def cmake_version():
    return re.search(r"project\(atoll\s+VERSION\s+([0-9.]+)", read("CMakeLists.txt")).group(1)


def manifest_wheel():
    wheels = manifest()["wheels"]
    assert len(wheels) == 1, wheels
    m = WHEEL_NAME.match(os.path.basename(wheels[0]))
    assert m, wheels[0]
    return m


def install_doc():
    return read("docs", "install.md")


def documented_platform():
    tags = set(re.findall(r"manylinux_\d+_\d+_x86_64", install_doc()))
    assert len(tags) == 1, f"docs/install.md should name one manylinux tag, names {tags}"
    return tags.pop()


def documented_glibc():
    major, minor = re.match(r"manylinux_(\d+)_(\d+)_", documented_platform()).groups()
    return int(major), int(minor)


def documented_system_libraries():
    line = [ln for ln in install_doc().splitlines() if ln.startswith("System libraries")]
    assert len(line) == 1, "docs/install.md: one line starting 'System libraries' lists them"
    names = re.findall(r"`([^`]+)`", line[0])
    assert names
    return set(names)


# --- one version, stated once and checked everywhere ---------------------------------------------


def test_version_lives_in_cmakelists_and_agrees_everywhere():
    version = cmake_version()
    pyproject = tomllib.loads(read("pyproject.toml"))
    assert "version" in pyproject["project"]["dynamic"] and "version" not in pyproject["project"]
    meta = pyproject["tool"]["scikit-build"]["metadata"]["version"]
    assert meta["provider"] == "scikit_build_core.metadata.regex" and meta["input"] == "CMakeLists.txt"
    assert re.search(meta["regex"], read("CMakeLists.txt")).group("value") == version
    init = re.search(r"^__version__\s*=\s*[\"']([^\"']+)[\"']", read("python", "atoll", "__init__.py"), re.MULTILINE)
    assert init.group(1) == version, "python/atoll/__init__.py __version__"
    assert manifest()["version"] == version, "blender_manifest.toml version"
    assert manifest_wheel().group("version") == version, "blender_manifest.toml wheel name"


def test_wheel_builds_skip_tests_and_benchmarks():
    defines = tomllib.loads(read("pyproject.toml"))["tool"]["scikit-build"]["cmake"]["define"]
    assert defines["ATOLL_BUILD_TESTS"] == "OFF" and defines["ATOLL_BUILD_BENCHMARKS"] == "OFF"
    assert defines["ATOLL_BUILD_PYTHON"] == "ON"


def test_manifest_states_the_blender_range_and_the_documented_wheel():
    m = manifest()
    parse = lambda v: tuple(int(x) for x in v.split("."))  # noqa: E731
    assert parse(m["blender_version_min"]) <= (4, 5, 0)
    # Exclusive maximum: 5.1 (Python 3.13) is not supported by a cp311 wheel.
    assert parse(m["blender_version_max"]) == (5, 1, 0)
    assert m["platforms"] == ["linux-x64"]
    wheel = manifest_wheel()
    assert wheel.group("python") == wheel.group("abi") == "cp311"
    assert wheel.group("platform") == documented_platform()
    assert "Python 3.11" in install_doc()


# --- the add-on's engine loader names a Python mismatch ------------------------------------------


def load_engine():
    spec = importlib.util.spec_from_file_location("atoll_addon_engine_under_test", os.path.join(ROOT, "addon", "engine.py"))
    engine = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(engine)
    return engine


def test_engine_names_the_python_it_is_built_for(tmp_path):
    engine = load_engine()
    running = "{}.{}".format(*sys.version_info[:2])
    other = tmp_path / "other"
    other.mkdir()
    (other / "blender_manifest.toml").write_text('wheels = ["./wheels/atoll-0.1.0-cp399-cp399-manylinux_2_35_x86_64.whl"]\n')
    assert engine._python_mismatch([str(other)]) == (
        f"Atoll's engine is built for Python 3.99; this Blender runs Python {running}"
    )
    package = tmp_path / "atoll"
    package.mkdir()
    (package / "_atoll.cpython-399-x86_64-linux-gnu.so").write_bytes(b"")
    assert "built for Python 3.99" in engine._python_mismatch([str(package)])
    # The repository's own manifest names this Python (3.11): no mismatch, the real error shows.
    assert engine._python_mismatch([ROOT]) is None
    assert engine._python_mismatch([str(tmp_path / "missing")]) is None


def test_engine_reports_the_mismatch_instead_of_the_import_error(monkeypatch):
    engine = load_engine()
    monkeypatch.setattr(
        engine.importlib,
        "import_module",
        lambda name: (_ for _ in ()).throw(ModuleNotFoundError("No module named 'atoll._atoll'")),
    )
    monkeypatch.setattr(engine, "_engine_pythons", lambda dirs=None: {"3.99"})
    engine.reset()
    assert not engine.available()
    assert engine.import_error().startswith("Atoll's engine is built for Python 3.99; this Blender runs Python ")
    with pytest.raises(engine.EngineMissingError, match="built for Python 3.99"):
        engine.get()
    monkeypatch.setattr(engine, "_engine_pythons", lambda dirs=None: set())
    engine.reset()
    assert engine.import_error() == "ModuleNotFoundError: No module named 'atoll._atoll'"


# --- the shipped wheel ------------------------------------------------------------------------------

_BUILD = {}


@pytest.fixture(scope="module")
def extension(tmp_path_factory):
    """(zip path, wheel path extracted from the zip)"""
    version = cmake_version()
    dist = os.environ.get("ATOLL_DIST", os.path.join(ROOT, "dist"))
    archive = os.path.join(dist, f"atoll-{version}-linux-x64.zip")
    if not os.path.exists(archive):
        if os.environ.get("ATOLL_BUILD_WHEEL") != "1":
            pytest.skip(
                f"no extension built ({archive}): run `make extension`, or set ATOLL_BUILD_WHEEL=1 "
                "to build it here (a second native build in build-wheel/)"
            )
        if "failed" in _BUILD:  # a module fixture that fails runs again for each test: build once
            pytest.fail(_BUILD["failed"])
        dist = str(tmp_path_factory.mktemp("dist"))
        run = subprocess.run(
            [sys.executable, os.path.join(ROOT, "scripts", "build_extension.py"), "--out", dist],
            capture_output=True,
            text=True,
            timeout=3000,
        )
        if run.returncode != 0:
            _BUILD["failed"] = "scripts/build_extension.py failed:\n" + run.stderr[-4000:]
            pytest.fail(_BUILD["failed"])
        archive = run.stdout.strip().splitlines()[-1]
    with zipfile.ZipFile(archive) as z:
        shipped = z.read("blender_manifest.toml").decode()
        if tomllib.loads(shipped) != manifest():
            pytest.skip(f"{archive} was built from another blender_manifest.toml (stale): run `make extension`")
        wheel_name = os.path.basename(manifest()["wheels"][0])
        out = tmp_path_factory.mktemp("wheel")
        z.extract("wheels/" + wheel_name, out)
    wheel = os.path.join(out, "wheels", wheel_name)
    beside = os.path.join(os.path.dirname(archive), wheel_name)
    if os.path.exists(beside):
        with open(beside, "rb") as a, open(wheel, "rb") as b:
            assert a.read() == b.read(), f"{beside} differs from the wheel in {archive}"
    return archive, wheel


@pytest.fixture(scope="module")
def unpacked(extension, tmp_path_factory):
    root = tmp_path_factory.mktemp("unpacked")
    with zipfile.ZipFile(extension[1]) as z:
        z.extractall(root)
    return str(root)


def elf_files(root):
    found = []
    for dirpath, _, names in os.walk(root):
        for name in names:
            path = os.path.join(dirpath, name)
            with open(path, "rb") as f:
                if f.read(4) == b"\x7fELF":
                    found.append(path)
    return sorted(found)


def readelf(path, *flags):
    if shutil.which("readelf") is None:
        pytest.skip("readelf (binutils) is not installed")
    return subprocess.run(["readelf", "-W", *flags, path], capture_output=True, text=True, check=True).stdout


def dynamic(path, tag):
    return re.findall(rf"\({tag}\)\s+[^\[]*\[([^\]]*)\]", readelf(path, "-d"))


def test_wheel_name_metadata_and_version(extension):
    wheel = os.path.basename(extension[1])
    m = WHEEL_NAME.match(wheel)
    assert m.group("version") == cmake_version()
    assert m.group("platform") == documented_platform()
    with zipfile.ZipFile(extension[1]) as z:
        info = f"atoll-{cmake_version()}.dist-info"
        metadata = z.read(f"{info}/METADATA").decode()
        wheel_file = z.read(f"{info}/WHEEL").decode()
    assert re.search(r"^Name: atoll$", metadata, re.MULTILINE)
    assert re.search(rf"^Version: {re.escape(cmake_version())}$", metadata, re.MULTILINE)
    assert re.search(r"^Requires-Dist: numpy<2", metadata, re.MULTILINE)
    assert f"Tag: cp311-cp311-{documented_platform()}" in wheel_file
    assert "Root-Is-Purelib: false" in wheel_file


def test_wheel_layout(unpacked):
    names = {os.path.relpath(os.path.join(d, n), unpacked) for d, _, ns in os.walk(unpacked) for n in ns}
    for py in os.listdir(os.path.join(ROOT, "python", "atoll")):
        if py.endswith(".py"):
            assert f"atoll/{py}" in names, f"python/atoll/{py} is not in the wheel (a stale dist/? run `make extension`)"
    assert any(re.fullmatch(r"atoll/_atoll\.cpython-311-x86_64-linux-gnu\.so", n) for n in names)
    assert "atoll/lib/libembree3.so.3" in names  # opened with dlopen from _atoll's folder
    assert any(re.fullmatch(r"atoll\.libs/libopenvdb-[0-9a-f]+\.so\.10\..*", n) for n in names), "OpenVDB 10 bundled"
    assert not any("libtbb" in n for n in names), "TBB is shared with Blender, never bundled"
    assert not any(re.search(r"openvdb.*\.so\.(1[1-9]|[2-9]\d)", n) for n in names)
    assert f"atoll-{cmake_version()}.data/scripts/atoll" in names  # the CLI, bin/atoll once installed


def test_every_needed_library_is_bundled_or_documented(unpacked):
    elves = elf_files(unpacked)
    bundled = {os.path.basename(p) for p in elves}
    for p in elves:
        bundled.update(dynamic(p, "SONAME"))
    system = documented_system_libraries()
    assert "libtbb.so.12" in system
    unexplained = {}
    for p in elves:
        missing = [n for n in dynamic(p, "NEEDED") if n not in bundled and n not in system]
        if missing:
            unexplained[os.path.relpath(p, unpacked)] = missing
    assert not unexplained, f"neither bundled nor in docs/install.md's system list: {unexplained}"
    module = [p for p in elves if os.path.basename(p).startswith("_atoll")][0]
    needed = dynamic(module, "NEEDED")
    assert any(re.match(r"libopenvdb-[0-9a-f]+\.so\.10\.", n) for n in needed), needed
    assert not any("embree" in n for n in needed)  # never linked: opened privately at run time
    assert "libtbb.so.12" in needed


def test_glibc_level_is_the_documented_one(unpacked):
    level = documented_glibc()
    needs = set()
    for p in elf_files(unpacked):
        needs.update((int(a), int(b)) for a, b in re.findall(r"Name: GLIBC_(\d+)\.(\d+)", readelf(p, "-V")))
    assert needs and max(needs) <= level, f"symbols need glibc {max(needs)}, docs/install.md says {level}"


def test_the_module_exports_only_its_init(unpacked):
    if shutil.which("nm") is None:
        pytest.skip("nm (binutils) is not installed")
    module = [p for p in elf_files(unpacked) if os.path.basename(p).startswith("_atoll")][0]
    out = subprocess.run(["nm", "-D", "--defined-only", module], capture_output=True, text=True, check=True).stdout
    assert [ln.split()[-1] for ln in out.splitlines() if ln.strip()] == ["PyInit__atoll"]


def test_the_unpacked_wheel_runs_without_the_build_tree(unpacked, tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "LD_LIBRARY_PATH", "ATOLL_EMBREE_LIBRARY")}
    env["PYTHONPATH"] = unpacked
    script = (
        "import os, sys, atoll\n"
        f"assert atoll.__file__.startswith({unpacked!r}), atoll.__file__\n"
        "scene = atoll.default_scene(); scene['island']['grid']['resolution'] = [32, 32]\n"
        "island = atoll.generate_island(scene)\n"
        "vdb = atoll.write_height_vdb(island, os.path.join(sys.argv[1], 'h.vdb'))\n"
        "print('OK', atoll.__version__, island.height.shape, [g['name'] for g in atoll.vdb_summary(vdb)],\n"
        "      float(atoll.sky_exposure(island, rays=4).mean()))\n"
    )
    run = subprocess.run(
        [sys.executable, "-c", script, str(tmp_path)], capture_output=True, text=True, env=env, cwd=str(tmp_path), timeout=300
    )
    assert run.returncode == 0, run.stderr[-3000:]
    assert f"OK {cmake_version()} (32, 32)" in run.stdout and "density" in run.stdout
    cli = os.path.join(unpacked, "atoll.scripts", "atoll")
    os.chmod(cli, os.stat(cli).st_mode | stat.S_IXUSR)
    run = subprocess.run([cli, "scene", "--default"], capture_output=True, text=True, env=env, timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    assert '"island"' in run.stdout
