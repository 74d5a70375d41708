#!/usr/bin/env python3
"""Draws the engine's layers as the build declares them (the atoll_layer() calls of
native/CMakeLists.txt) into docs/images/layers.svg and .png, with graphviz's ``dot``.

    python3 scripts/layers_diagram.py      # needs graphviz (Debian: apt-get install graphviz)
"""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FRONT_ENDS = {"bindings (_atoll)": "pipeline", "CLI (atoll)": "pipeline"}
WHAT = {
    "core": "grids, vectors, splines, RNG,\nerrors, progress, TriangleMesh,\nGroundQuery",
    "terrain": "six representations:\nground query + erodible part",
    "flow": "strokes, grids, terrain wind,\nStable Fluids, Kelvinlets",
    "mesh": "height fields and volumes\n-> triangles",
    "island": "coral reef islands (ch. 2)",
    "erosion": "particle erosion (ch. 5)",
    "ecosystem": "environmental objects (ch. 3)",
    "io": "files (EXR PNG PLY VDB)\nscene/: document + one reader\nper section",
    "pipeline": "runs a scene's sections,\nresolves their links",
}


def layers():
    text = (ROOT / "native" / "CMakeLists.txt").read_text()
    found = {}
    for m in re.finditer(r"^atoll_layer\((\w+)([^)]*)\)", text, re.M):
        words = m.group(2).split()
        uses = []
        if "USES" in words:
            for w in words[words.index("USES") + 1 :]:
                if w.isupper():
                    break
                uses.append(w)
        found[m.group(1)] = uses
    return found


def dot_source(graph):
    # Draw each layer's direct dependencies minus those implied through another dependency.
    def below(n, seen=None):
        seen = set() if seen is None else seen
        for u in graph.get(n, []):
            if u not in seen:
                seen.add(u)
                below(u, seen)
        return seen

    lines = [
        "digraph layers {",
        '  rankdir=BT; node [shape=box, style="rounded,filled", fillcolor="#eef5f8", fontname="Helvetica"];',
        '  edge [color="#557788"];',
    ]
    for n in graph:
        label = n + "/\\n" + WHAT.get(n, "").replace("\n", "\\n")
        lines.append(f'  "{n}" [label="{label}"];')
    for n, uses in graph.items():
        direct = [u for u in uses if not any(u in below(v) for v in uses if v != u)]
        for u in direct:
            lines.append(f'  "{n}" -> "{u}";')
    for f, target in FRONT_ENDS.items():
        lines.append(f'  "{f}" [fillcolor="#f8f1e4"]; "{f}" -> "{target}";')
    lines.append("}")
    return "\n".join(lines) + "\n"


def main():
    graph = layers()
    if not graph:
        sys.exit("no atoll_layer() calls found in native/CMakeLists.txt")
    src = dot_source(graph)
    out = ROOT / "docs" / "images"
    for fmt in ("svg", "png"):
        subprocess.run(["dot", f"-T{fmt}", "-Gdpi=110", "-o", str(out / f"layers.{fmt}")], input=src, text=True, check=True)
    print(f"wrote {out / 'layers.svg'} and layers.png ({len(graph)} layers)")


if __name__ == "__main__":
    main()
