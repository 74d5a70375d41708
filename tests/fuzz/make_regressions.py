#!/usr/bin/env python3
"""Writes the regression inputs of tests/fuzz/regressions/ (the inputs of the issue "No input
crashes, hangs or exhausts the engine"); scripts/fuzz.sh runs each once through its target.

    python3 tests/fuzz/make_regressions.py DEFAULT_SCENE.json   # from `atoll scene --default`

The PLY and VDB ones are damaged copies of seeds of tests/fuzz/corpus/{ply,vdb}."""

import copy
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "regressions")
DEPTH = 100000


def write(target, name, text):
    os.makedirs(os.path.join(OUT, target), exist_ok=True)
    mode = "wb" if isinstance(text, bytes) else "w"
    with open(os.path.join(OUT, target, name), mode) as f:
        f.write(text)


def scene_text(obj):
    return json.dumps(obj, separators=(",", ":"))


def main():
    default = json.load(open(sys.argv[1]))

    def island(edit):
        s = copy.deepcopy(default)
        edit(s["island"])
        return scene_text(s)

    def shift(points, by):
        return [[p[0] + by, p[1] + by] + list(p[2:]) for p in points]

    isl = {
        "grid_center_1e308.json": island(lambda i: i["grid"].__setitem__("center", [1e308, 1e308])),
        "ring_point_1e307.json": island(lambda i: i["rings"][0]["points"].__setitem__(0, [1e307, 1e307])),
        "wind_width_1e308.json": island(lambda i: i["wind"][0].__setitem__("width", 1e308)),
        "wind_width_1e-5.json": island(lambda i: i["wind"][0].__setitem__("width", 1e-5)),
    }
    for by, tag in ((1e15, "1e15"), (1e18, "1e18")):

        def far(i, by=by):
            i["rings"][0]["points"] = shift(i["rings"][0]["points"], by)
            i["wind"][0]["points"] = shift(i["wind"][0]["points"], by)

        isl[f"wind_and_ring_at_{tag}.json"] = island(far)
    # A number out of double range (the parser's own overflow).
    marked = copy.deepcopy(default)
    marked["island"]["water_level"] = 271828.5
    isl["water_level_1e400.json"] = scene_text(marked).replace("271828.5", "1e400", 1)
    deep_array = '{"schema":"atoll.scene","version":1,"unknown":' + "[" * DEPTH + "]" * DEPTH + "}"
    for name, text in isl.items():
        write("island", name, text)
        write("scene", name, text)
    write("scene", "unknown_key_array_depth_100000.json", deep_array)
    write("island", "unknown_key_array_depth_100000.json", deep_array)

    def erosion(section):
        return scene_text({"erosion": section})

    ero = {
        "particle_object_depth_100000.json": '{"erosion":{"preset":"rain","particle":'
        + '{"a":' * DEPTH
        + "0"
        + "}" * DEPTH
        + "}}",
        "air_stroke_y_2147483647.json": erosion(
            {
                "preset": "rain",
                "terrain": {"cells": [24, 24]},
                "flow": {
                    "air": {
                        "kind": "strokes",
                        "strokes": [{"points": [[0.0, 0.0, 50.0], [100.0, 2147483647.0, 50.0]], "width": 40.0, "speed": 5.0}],
                    }
                },
            }
        ),
        "flow_5.json": erosion({"preset": "rain", "flow": 5}),
        "number_1e400.json": '{"erosion":{"preset":"rain","gravity":1e400}}',
        "cell_size_1e308.json": erosion({"preset": "rain", "terrain": {"cells": [24, 24], "cell_size": 1e308}}),
        "particles_10000000.json": erosion({"preset": "rain", "particles": 10000000}),
        "stable_fluids_cells_2000_2000_200.json": erosion(
            {
                "preset": "underwater",
                "terrain": {"cells": [24, 24]},
                "flow": {"water": {"kind": "stable_fluids", "inflow": [1.0, 0.0, 0.0], "cells": [2000, 2000, 200]}},
            }
        ),
        # A flow file damaged as in the issue (leaked 532 KB in RootNode::readTopology).
        "flow_vdb_truncated.json": erosion(
            {
                "preset": "rain",
                "terrain": {"cells": [24, 24]},
                "flow": {"air": {"kind": "vdb", "path": "tests/fuzz/regressions/vdb/truncated.vdb"}},
            }
        ),
        "flow_vdb_bitflip.json": erosion(
            {
                "preset": "rain",
                "terrain": {"cells": [24, 24]},
                "flow": {"air": {"kind": "vdb", "path": "tests/fuzz/regressions/vdb/bitflip_topology.vdb"}},
            }
        ),
    }
    for name, text in ero.items():
        write("erosion", name, text)
        write("scene", name, text)

    # Damaged PLY and VDB seeds.
    ply = open(os.path.join(HERE, "corpus", "ply", "island_r8.ply"), "rb").read()
    write("ply", "truncated.ply", ply[: len(ply) // 2])
    head = ply.index(b"end_header\n") + len(b"end_header\n")
    b = bytearray(ply)
    b[head + 5] ^= 0x40  # a vertex coordinate
    b[len(b) - 3] ^= 0x80  # the last face index: out of range
    write("ply", "bitflip.ply", bytes(b))
    b = bytearray(ply)
    at = ply.index(b"element vertex ") + len(b"element vertex ")
    b[at] = ord("9")  # claims more vertices than there are
    write("ply", "bitflip_vertex_count.ply", bytes(b))

    vdb = open(os.path.join(HERE, "corpus", "vdb", "vel_density_zip.vdb"), "rb").read()
    write("vdb", "truncated.vdb", vdb[: int(len(vdb) * 0.6)])
    write("vdb", "truncated_header.vdb", vdb[:40])
    # Flip a bit in the first grid's topology: the first child mask of the root's child.
    first_pos = vdb.index(b"UniformScaleTranslateMap") + len(b"UniformScaleTranslateMap") + 144
    b = bytearray(vdb)
    b[first_pos + 4 + 12 + 8 + 12 + 100] ^= 0x10
    write("vdb", "bitflip_topology.vdb", bytes(b))
    b = bytearray(vdb)
    b[len(vdb) // 2] ^= 0x01  # inside compressed voxel data
    write("vdb", "bitflip_data.vdb", bytes(b))
    b = bytearray(vdb)
    grid_type = vdb.index(b"Tree_vec3s_5_4_3")
    b[grid_type + len(b"Tree_vec3s_5_4_3") + 4 + 8 + 8 + 6] ^= 0x40  # the end position: beyond the file
    write("vdb", "bitflip_descriptor.vdb", bytes(b))


if __name__ == "__main__":
    main()
