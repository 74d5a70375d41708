"""The typed stubs of the native module (python/atoll/_atoll.pyi) are those the built module gives,
and name every public function and class it has."""

import ast
import os
import subprocess
import sys

import pytest

import atoll
from atoll import _atoll

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
STUB = os.path.join(ROOT, "python", "atoll", "_atoll.pyi")


def test_committed_stubs_match_the_built_module():
    pytest.importorskip("pybind11_stubgen")
    run = subprocess.run(
        [sys.executable, os.path.join(ROOT, "scripts", "make_stubs.py"), "--check"],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": os.path.dirname(os.path.dirname(atoll.__file__))},
    )
    assert run.returncode == 0, run.stdout + run.stderr


def test_stubs_name_every_public_name_and_ship_with_the_package():
    text = open(STUB, encoding="utf-8").read()
    public = [n for n in dir(_atoll) if not n.startswith("_")]
    missing = [n for n in public if f"def {n}(" not in text and f"class {n}" not in text and f"{n}: " not in text]
    assert not missing, missing
    assert os.path.exists(os.path.join(ROOT, "python", "atoll", "py.typed"))
    # the results are typed: the API's two result types are classes of the stubs
    assert "def erode(" in text and "-> ErosionResult" in text and "-> Island" in text


def test_the_package_stub_re_exports_every_lazily_loaded_name():
    """atoll/__init__.pyi gives type checkers the names __init__.py loads on first use."""
    with open(os.path.join(ROOT, "python", "atoll", "__init__.pyi"), encoding="utf-8") as f:
        tree = ast.parse(f.read())
    imports = [node for node in tree.body if isinstance(node, ast.ImportFrom) and node.level == 1]
    exported = {(node.module, a.name) for node in imports if node.module for a in node.names if a.asname == a.name}
    modules = {a.name for node in imports if node.module is None for a in node.names}
    assert exported == {(module, name) for name, module in atoll._NAMES.items()}
    assert modules == set(atoll._MODULES)
