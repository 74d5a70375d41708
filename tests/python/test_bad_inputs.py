"""The bad-input corpus (tests/bad_inputs/, made by make_cases.py) through the CLI and the Python API.

Every case must be refused with a clear error naming the JSON path and the bad value, a non-zero
exit status (the manifest's, when it gives one), no C++ internals in the message, the output folder
exactly as it was, in under a second. Environment:

    ATOLL_CLI                    the CLI to test (default: $ATOLL_BUILD_DIR/bin/atoll, build/bin/atoll)
    ATOLL_BAD_INPUT_TIME_LIMIT   seconds a refusal may take (default 1; raise it for sanitizer builds)
    ATOLL_BAD_INPUT_MEMORY_GB    address-space limit of each run in GiB (default 8; 0: none, for ASan)
    ATOLL_SKIP_PYTHON_API=1      only the CLI

The Python API runs in a child process (a case the engine wrongly accepts must not take pytest
down or keep it busy), with the same timeout.
"""

import importlib.util
import json
import os
import re
import resource
import subprocess
import sys
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CORPUS = os.path.join(ROOT, "tests", "bad_inputs")
BUILD = os.environ.get("ATOLL_BUILD_DIR", os.path.join(ROOT, "build"))
CLI = os.path.join(ROOT, os.environ.get("ATOLL_CLI", os.path.join(BUILD, "bin", "atoll")))  # relative to the repository
TIME_LIMIT = float(os.environ.get("ATOLL_BAD_INPUT_TIME_LIMIT", "1"))
MEMORY_GB = float(os.environ.get("ATOLL_BAD_INPUT_MEMORY_GB", "8"))
SKIP_PYTHON = os.environ.get("ATOLL_SKIP_PYTHON_API") == "1"
TIMEOUT = 10.0

with open(os.path.join(CORPUS, "cases.json")) as f:
    CASES = json.load(f)
IDS = [c["file"] for c in CASES]

# What must never reach a user: C++ exception texts, library internals, crash reports.
INTERNALS = (
    "terminate called",
    "Segmentation",
    "std::bad_alloc",
    "bad_alloc",
    "json.exception",
    "basic_string",
    "std::",
    "what():",
    "Aborted",
    "core dumped",
    "AddressSanitizer",
    "LeakSanitizer",
    "UndefinedBehaviorSanitizer",
    "runtime error:",
    "vector::",
    "bad_array_new_length",
    "[json.",
    "Traceback",
    "nlohmann",
    "openvdb::",
    "Iex::",
    "LookupError",
    "IoError:",
    "KeyError",
    "RuntimeError:",
)


def _limit_memory():
    if MEMORY_GB > 0:
        limit = int(MEMORY_GB * (1 << 30))
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


def _make_cases():
    spec = importlib.util.spec_from_file_location("atoll_make_bad_cases", os.path.join(CORPUS, "make_cases.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session")
def generated(tmp_path_factory):
    """Writes the cases too big to commit, once per session; returns name -> path."""
    folder = tmp_path_factory.mktemp("generated")
    made = {}
    maker = None

    def get(case):
        nonlocal maker
        name = case["generated"]
        if name not in made:
            if maker is None:
                maker = _make_cases()
            path = folder / os.path.basename(case["file"])
            path.write_bytes(maker.generated_document(name))
            made[name] = str(path)
        return made[name]

    return get


def _tokens(path):
    return [int(i) if i else k for k, i in re.findall(r"([^.\[\]]+)|\[(\d+)\]", path)]


def scene_argument(case, tmp_path, generated):
    """The scene path the case is run on (prepared in tmp_path where the case needs it)."""
    name = os.path.basename(case["file"])
    if case.get("generated"):
        return generated(case)
    if case.get("no_file"):
        return str(tmp_path / "in" / name)
    if case.get("scene_is_dir"):
        (tmp_path / "in" / name).mkdir(parents=True)
        return str(tmp_path / "in" / name)
    if case.get("scene"):
        return os.path.join(CORPUS, case["scene"])
    source = os.path.join(CORPUS, case["file"])
    if case.get("rewrite"):
        with open(source) as f:
            doc = json.load(f)
        for path in case["rewrite"]:
            node = doc
            tokens = _tokens(path)
            for k in tokens[:-1]:
                node = node[k]
            node[tokens[-1]] = os.path.join(os.path.dirname(source), node[tokens[-1]])
        (tmp_path / "in").mkdir(exist_ok=True)
        target = tmp_path / "in" / name
        target.write_text(json.dumps(doc))
        return str(target)
    return source


def snapshot(folder):
    state = {}
    for base, dirs, files in os.walk(folder):
        for d in dirs:
            state[os.path.relpath(os.path.join(base, d), folder)] = "<folder>"
        for f in files:
            p = os.path.join(base, f)
            with open(p, "rb") as fh:
                state[os.path.relpath(p, folder)] = fh.read()
    return state


def _names(text, path):
    """The message names `path` exactly: not as the prefix of a longer key (`a.b` in `a.bc` or `a.b.c`);
    a deeper index (`a.b[0]`) counts, it is the value under `a.b`."""
    return re.search(re.escape(path) + r"(?![\w.])", text) is not None


def _has_value(text, value):
    return re.search(r"(?<![\w.+-])" + re.escape(value) + r"(?![\w])", text) is not None


def message_problems(case, message, value_hint=None):
    """What the error message lacks, as a list of sentences."""
    problems = []
    paths = case.get("path")
    if paths is not None:
        paths = [paths] if isinstance(paths, str) else paths
        if not any(_names(message, p) for p in paths):
            problems.append(f"path {' or '.join(paths)} not named")
    value = case.get("value")
    if value is not None and not _has_value(message, value):
        problems.append(f"value {value} not named")
    for text in case.get("contains", []):
        if text not in message:
            problems.append(f"'{text}' not in the message")
    if case.get("contains_any") and not any(t in message for t in case["contains_any"]):
        problems.append(f"none of {case['contains_any']} in the message")
    return problems


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_cli_refuses(case, tmp_path, generated):
    scene = scene_argument(case, tmp_path, generated)
    out = tmp_path / "out"
    out.mkdir()
    (out / "sentinel.txt").write_text("left as it was\n")
    for d in case.get("out_dirs", []):
        (out / d).mkdir()
    before = snapshot(out)
    command = [CLI] + case["run"] + [scene]
    if "validate" not in case["run"]:
        command += ["-o", str(out / "sentinel.txt") if case.get("out_is_file") else str(out)]
    command += case["args"]
    t0 = time.monotonic()
    try:
        run = subprocess.run(command, capture_output=True, timeout=TIMEOUT, preexec_fn=_limit_memory, cwd=tmp_path)
    except subprocess.TimeoutExpired:
        run = None
    if run is None:
        pytest.fail(f"hang: no answer in {TIMEOUT:.0f} s: {' '.join(command)}", pytrace=False)
    wall = time.monotonic() - t0
    stderr = run.stderr.decode("utf-8", "replace")
    problems = []
    if run.returncode < 0:
        problems.append(f"crash: killed by signal {-run.returncode}")
    elif run.returncode == 0:
        problems.append("exit 0 on a bad input")
    elif case.get("exit") is not None and run.returncode != case["exit"]:
        problems.append(f"exit {run.returncode}, expected {case['exit']}")
    if run.returncode != 0:
        problems += message_problems(case, stderr)
    leaked = [w for w in INTERNALS if w in stderr]
    if leaked:
        problems.append(f"C++ internals in the message: {leaked}")
    after = snapshot(out)
    if after != before:
        added = sorted(set(after) - set(before))
        changed = sorted(k for k in before if after.get(k) != before[k])
        problems.append(f"output folder changed: added {added}, changed or removed {changed}")
    if wall > TIME_LIMIT:
        problems.append(f"slow: {wall:.2f} s > {TIME_LIMIT:g} s")
    if problems:
        pytest.fail("; ".join(problems) + f"\n  exit {run.returncode}, stderr: {stderr.strip()[:600]}", pytrace=False)


CHILD = r"""
import json, os, sys
sys.path.insert(0, sys.argv[1])
import atoll
function, kind, path = sys.argv[2], sys.argv[3], sys.argv[4]
if kind == "path":
    arg = path
else:
    with open(path, "rb") as f:
        data = f.read()
    arg = data.decode("utf-8") if kind == "text" else json.loads(data)
try:
    getattr(atoll, function)(arg)
except BaseException as err:
    kind = "ValueError" if isinstance(err, ValueError) else "OSError" if isinstance(err, OSError) else "other"
    print(json.dumps({"kind": kind, "type": type(err).__module__ + "." + type(err).__name__, "message": str(err)}))
else:
    print(json.dumps({"kind": "none"}))
"""


@pytest.mark.skipif(SKIP_PYTHON, reason="ATOLL_SKIP_PYTHON_API=1")
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_python_api_refuses(case, tmp_path, generated):
    if not case.get("python"):
        pytest.skip("no Python API equivalent")
    scene = scene_argument(case, tmp_path, generated)
    kind = case.get("python_arg", "path" if case["python"] == "load_scene" else "document")
    command = [sys.executable, "-c", CHILD, os.path.join(BUILD, "python"), case["python"], kind, scene]
    try:
        run = subprocess.run(command, capture_output=True, timeout=TIMEOUT, preexec_fn=_limit_memory, cwd=tmp_path)
    except subprocess.TimeoutExpired:
        run = None
    if run is None:
        pytest.fail(f"hang: atoll.{case['python']} gave no answer in {TIMEOUT:.0f} s", pytrace=False)
    stderr = run.stderr.decode("utf-8", "replace")
    if run.returncode != 0:
        pytest.fail(f"crash: the Python process ended with {run.returncode}: {stderr.strip()[-600:]}", pytrace=False)
    result = json.loads(run.stdout.decode().strip().splitlines()[-1])
    if result["kind"] == "none":
        pytest.fail(f"atoll.{case['python']} accepted the bad input", pytrace=False)
    problems = []
    if result["kind"] == "other":
        problems.append(f"raised {result['type']}, not a ValueError or OSError")
    problems += message_problems(case, result["message"])
    leaked = [w for w in INTERNALS if w in result["message"]]
    if leaked:
        problems.append(f"C++ internals in the message: {leaked}")
    if problems:
        pytest.fail("; ".join(problems) + f"\n  {result['type']}: {result['message'][:600]}", pytrace=False)


def test_manifest_covers_the_corpus():
    assert len(CASES) >= 250
    assert len(set(IDS)) == len(IDS), "case files must be unique (they are the test ids)"
    referenced = set()
    for case in CASES:
        virtual = case.get("generated") or case.get("no_file") or case.get("scene_is_dir") or case.get("scene")
        if case.get("scene"):
            referenced.add(case["scene"])
        if not virtual:
            assert os.path.isfile(os.path.join(CORPUS, case["file"])), case["file"]
            referenced.add(case["file"])
        for path in case.get("rewrite", []):
            with open(os.path.join(CORPUS, case["file"])) as f:
                node = json.load(f)
            for k in _tokens(path):
                node = node[k]
            referenced.add(os.path.normpath(os.path.join(os.path.dirname(case["file"]), node)))
        assert case["run"] and isinstance(case["args"], list)
        assert case.get("python") in (None, "generate_island", "erode", "validate_scene", "load_scene"), case
    on_disk = set()
    for base, dirs, files in os.walk(CORPUS):
        dirs[:] = [d for d in dirs if d != "__pycache__"]
        for f in files:
            rel = os.path.relpath(os.path.join(base, f), CORPUS)
            if rel not in ("cases.json", "make_cases.py"):
                on_disk.add(rel)
    assert on_disk - referenced == set(), "files of tests/bad_inputs/ no case uses"
