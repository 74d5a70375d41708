#!/usr/bin/env python3
"""Writes python/atoll/_atoll.pyi, the typed stubs of the native module, from the built module's
own signatures and docstrings (pybind11-stubgen), so that editors and type checkers see the
engine's API. Run after changing a binding; tests/python/test_stubs.py fails while the committed
stubs differ from what the build gives.

    PYTHONPATH=build/python .venv/bin/python scripts/make_stubs.py [--check]
"""

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STUB = ROOT / "python" / "atoll" / "_atoll.pyi"


def generate() -> str:
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(
            [sys.executable, "-m", "pybind11_stubgen", "atoll._atoll", "-o", tmp, "--numpy-array-wrap-with-annotated"],
            check=True,
            capture_output=True,
            text=True,
            env=dict(os.environ),
        )
        return (Path(tmp) / "atoll" / "_atoll.pyi").read_text()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="exit 1 if the committed stubs differ")
    text = generate()
    if ap.parse_args().check:
        same = STUB.exists() and STUB.read_text() == text
        print("stubs up to date" if same else f"{STUB} differs from the built module: run scripts/make_stubs.py")
        return 0 if same else 1
    STUB.write_text(text)
    print(f"wrote {STUB}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
