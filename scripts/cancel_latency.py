#!/usr/bin/env python3
"""How long a job's cancel() takes to return control (what Esc costs the artist), as medians of
three: an erosion job (rain, 10^6 particles x 1 iteration on 256 x 256 cells) cancelled 0.5 s in.

    PYTHONPATH=build/python .venv/bin/python scripts/cancel_latency.py [--old-addon REV]

--old-addon REV also times the add-on's own job class of an older revision (addon/erosion_job.py
at REV, e.g. a08433b, before jobs moved into atoll.jobs) on the same engine and scene.
"""

import argparse
import importlib.util
import os
import statistics
import subprocess
import sys
import tempfile
import time

import atoll
from atoll import erosion_spec, jobs

SCENE = {"erosion": {"preset": "rain", "particles": 1000000, "iterations": 1, "terrain": {"cells": [256, 256]}}}


def median_cancel_ms(make_job, runs=3):
    times = []
    for _ in range(runs):
        job = make_job()
        job.start()
        time.sleep(0.5)
        t0 = time.monotonic()
        job.cancel()
        times.append(1000.0 * (time.monotonic() - t0))
        job.wait(60)
    return statistics.median(times), times


def old_job_module(rev):
    source = subprocess.run(["git", "show", f"{rev}:addon/erosion_job.py"], check=True, capture_output=True, text=True).stdout
    path = os.path.join(tempfile.mkdtemp(), "old_erosion_job.py")
    with open(path, "w", encoding="utf-8") as f:
        f.write(source)
    spec = importlib.util.spec_from_file_location("old_erosion_job", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--old-addon", metavar="REV")
    a = ap.parse_args()
    if a.old_addon:
        old = old_job_module(a.old_addon)
        m, t = median_cancel_ms(lambda: old.ErosionJob(old.ErosionInputs(scene=SCENE), atoll))
        print(f"{a.old_addon} add-on ErosionJob.cancel: {m:.1f} ms (runs: {', '.join(f'{x:.1f}' for x in t)})")
    m, t = median_cancel_ms(lambda: jobs.ErosionJob(erosion_spec.ErosionInputs(scene=SCENE)))
    print(f"atoll.jobs.ErosionJob.cancel: {m:.1f} ms (runs: {', '.join(f'{x:.1f}' for x in t)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
