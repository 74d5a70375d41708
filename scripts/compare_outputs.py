#!/usr/bin/env python3
"""Fingerprints of what Atoll writes for its built-in scenes, to keep outputs byte-identical
through a restructuring.

    python3 scripts/compare_outputs.py --record tests/golden/outputs.json   # after a change that may alter outputs on purpose
    python3 scripts/compare_outputs.py --check  tests/golden/outputs.json   # every file must match

It runs the CLI (``build/bin/atoll`` or ``$ATOLL_CLI``) on the default island, on every
erosion preset, on the default ecosystem scene and on every shipped ecosystem scene
(presets/ecosystem/scenes), and hashes each file it writes (SHA-256). ``--mask-vdb-uuid`` zeroes the
36-byte UUID in VDB headers first, for comparing against a build older than the content-derived
UUIDs. A difference names the run and the file; the exit status is 1.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VDB_UUID = slice(21, 57)  # magic, file version, library major/minor, grid-offsets flag, then the UUID


def cli() -> str:
    return os.environ.get("ATOLL_CLI", str(ROOT / "build" / "bin" / "atoll"))


def presets() -> list[str]:
    out = subprocess.run([cli(), "presets"], check=True, capture_output=True, text=True).stdout
    return [line.split()[0] for line in out.splitlines() if line.strip()]


def runs() -> dict[str, list[str]]:
    r = {"island/default": ["island", "--stem", "island"]}
    for name in presets():
        r[f"erode/{name}"] = ["erode", "-p", name]
    r["ecosystem/default"] = ["ecosystem", "--stem", "ecosystem"]
    for scene in sorted((ROOT / "presets" / "ecosystem" / "scenes").glob("*.json")):
        r[f"ecosystem/{scene.stem}"] = ["ecosystem", str(scene), "--stem", scene.stem]
    return r


def digest(path: Path, mask_vdb_uuid: bool) -> str:
    data = bytearray(path.read_bytes())
    if mask_vdb_uuid and path.suffix == ".vdb" and len(data) >= VDB_UUID.stop:
        data[VDB_UUID] = b"0" * (VDB_UUID.stop - VDB_UUID.start)
    return hashlib.sha256(data).hexdigest()


def fingerprints(mask_vdb_uuid: bool, only: list[str] | None) -> dict[str, dict[str, str]]:
    result: dict[str, dict[str, str]] = {}
    for run, args in runs().items():
        if only and run not in only:
            continue
        with tempfile.TemporaryDirectory() as tmp:
            subprocess.run([cli(), *args, "-o", tmp], check=True, capture_output=True, text=True)
            result[run] = {p.name: digest(p, mask_vdb_uuid) for p in sorted(Path(tmp).iterdir())}
        print(f"  {run}: {len(result[run])} files", file=sys.stderr)
    return result


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--record", metavar="FILE")
    mode.add_argument("--check", metavar="FILE")
    ap.add_argument("--mask-vdb-uuid", action="store_true")
    ap.add_argument("--only", nargs="*", help="runs to compare (e.g. erode/rain)")
    a = ap.parse_args()
    got = fingerprints(a.mask_vdb_uuid, a.only)
    if a.record:
        Path(a.record).parent.mkdir(parents=True, exist_ok=True)
        Path(a.record).write_text(json.dumps(got, indent=1, sort_keys=True) + "\n")
        print(f"recorded {sum(len(v) for v in got.values())} files of {len(got)} runs in {a.record}")
        return 0
    want = json.loads(Path(a.check).read_text())
    bad = []
    for run, files in want.items():
        if a.only and run not in a.only:
            continue
        for name, h in files.items():
            g = got.get(run, {}).get(name)
            if g != h:
                bad.append(f"{run}: {name} " + ("is missing" if g is None else "differs"))
        for name in got.get(run, {}):
            if name not in files:
                bad.append(f"{run}: {name} is new")
    for line in bad:
        print("DIFFERENT " + line)
    print(f"{'FAIL' if bad else 'OK'}: {sum(len(v) for v in got.values())} files of {len(got)} runs compared")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
