"""Generates the bad-input corpus of tests/bad_inputs/ and its manifest cases.json.

    .venv/bin/python tests/bad_inputs/make_cases.py          # regenerate (needs build/bin/atoll or ATOLL_CLI)

Every case is one file (a scene document, a broken PLY/VDB file with the scene that references it)
and one entry of cases.json:

    {"file": "island/grid_center_huge.json",   # relative to tests/bad_inputs/
     "run": ["island"],                        # CLI subcommand (+ the case file, then -o OUT unless validate)
     "args": [],                               # extra CLI arguments, after the case file and -o
     "path": "island.grid.center[0]",          # the message must name this JSON path (a list: any one of them)
     "value": "1e+308",                        # and this value, as printf("%g") writes numbers (optional)
     "exit": 2,                                # expected exit status (null: any non-zero)
     "python": "generate_island",              # atoll function that must raise ValueError/OSError, or null
     "note": "..."}                            # why, where the expectation needed a choice

Optional keys: "contains" (substrings the message must hold, all of them), "contains_any" (at
least one), "python_arg" ("document": the parsed file, the default; "text": the file's text;
"path": the file's path), "rewrite" (JSON paths in the scene whose value is a file name relative
to the case file: the test makes them absolute), "out_dirs" (names the test creates as folders in
the output folder before the run), "out_is_file" (the -o target is a plain file), "no_file" (the
scene argument is a path that does not exist), "scene_is_dir" (it is a folder), "generated" (the
file is written at test time by generated_document(), too big to commit).

The rules the expectations follow are those of the issue "No input crashes, hangs or exhausts the
engine" (limits: coordinates |v| <= 1e7 m, lengths <= 2e7 m, grid resolution per side in [2, 8192],
100000 points per stroke, 1e6 samples per sampled stroke, depth 64, 64 MiB, particles in [1, 1e6],
iterations in [1, 1e4], particles x iterations <= 1e7, max_steps/max_bounces <= 1e5, 2^27 voxels,
Stable Fluids <= 256 cells per side and 2^22 cells, steps in [1, 1e4], 2^22 triangles).
Valid-looking parts are kept cheap: island grids of 64 x 64, erosion terrains of 24 x 24 cells,
10 particles x 1 iteration, so a case the engine wrongly accepts still ends quickly.
"""

import copy
import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
CLI = os.environ.get("ATOLL_CLI", os.path.join(os.environ.get("ATOLL_BUILD_DIR", os.path.join(ROOT, "build")), "bin", "atoll"))

HUGE = 1e308

# ---------------------------------------------------------------------------------------------
# documents


def _round(v):
    if isinstance(v, float):
        return round(v, 1)
    if isinstance(v, list):
        return [_round(x) for x in v]
    if isinstance(v, dict):
        return {k: _round(x) for k, x in v.items()}
    return v


def default_scene():
    text = subprocess.run([CLI, "scene", "--default"], capture_output=True, text=True, check=True).stdout
    scene = _round(json.loads(text))
    scene["island"]["grid"]["resolution"] = [64, 64]
    return scene


_TOKEN = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def _tokens(path):
    return [int(i) if i else k for k, i in _TOKEN.findall(path)]


def set_at(doc, path, value):
    """doc with doc[path] = value; missing objects on the way are created."""
    doc = copy.deepcopy(doc)
    t = _tokens(path)
    node = doc
    for k in t[:-1]:
        if isinstance(k, str) and (k not in node or not isinstance(node[k], (dict, list))):
            node[k] = {}
        node = node[k]
    node[t[-1]] = value
    return doc


def get_at(doc, path):
    node = doc
    for k in _tokens(path):
        node = node[k]
    return node


def delete_at(doc, path):
    doc = copy.deepcopy(doc)
    t = _tokens(path)
    node = doc
    for k in t[:-1]:
        node = node[k]
    del node[t[-1]]
    return doc


def g(v):
    """A number as C's printf("%g") writes it."""
    if isinstance(v, float) and math.isnan(v):
        return "nan"
    return "%g" % v


def type_name(v):
    """nlohmann::json's type_name() of a JSON value."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "boolean"
    if isinstance(v, (int, float)):
        return "number"
    if isinstance(v, str):
        return "string"
    if isinstance(v, list):
        return "array"
    return "object"


# Cheap erosion bases: 24 x 24 cells (x 12 layers for the voxel presets), 10 particles, 1 iteration.
VOXEL_PRESETS = ("coastal", "volcano", "tunnel", "wind", "karst", "multi", "meanders")


def erosion_base(preset="rain", **over):
    cells = [24, 24, 12] if preset in VOXEL_PRESETS else [24, 24]
    e = {"preset": preset, "particles": 10, "iterations": 1, "terrain": {"cells": cells}}
    e.update(over)
    return {"erosion": e}


# ---------------------------------------------------------------------------------------------
# the corpus

CASES = []
FILES = {}  # relative file -> bytes


def add(file, data=None, *, run, path=None, value=None, exit=2, python=None, args=None, **extra):
    if data is not None:
        if isinstance(data, (dict, list)):
            data = json.dumps(data, separators=(",", ":")).encode()
        elif isinstance(data, str):
            data = data.encode()
        assert file not in FILES, file
        FILES[file] = data
    case = {"file": file, "run": run, "args": args or [], "path": path, "exit": exit, "python": python}
    if value is not None:
        case["value"] = value
    case.update(extra)
    assert all(c["file"] != file for c in CASES), file
    CASES.append(case)


def island_case(name, doc, path, value=None, note=None, **extra):
    kw = {"note": note} if note else {}
    kw.update(extra)
    add(f"island/{name}.json", doc, run=["island"], path=path, value=value, python="generate_island", **kw)


def erosion_case(name, doc, path, value=None, note=None, exit=2, **extra):
    kw = {"note": note} if note else {}
    kw.update(extra)
    add(f"erosion/{name}.json", doc, run=["erode"], path=path, value=value, exit=exit, python="erode", **kw)


def island_cases(S):
    def bad(name, path, v, value=None, **kw):
        island_case(name, set_at(S, path, v), kw.pop("expect_path", path), value, **kw)

    def typed(name, path, v, **kw):
        bad(name, path, v, type_name(v), **kw)

    # top level
    typed("schema_number", "schema", 5)
    bad("schema_wrong", "schema", "atoll.scen", "atoll.scen")
    bad("version_3", "version", 3, "3")
    bad("version_0", "version", 0, "0")
    bad("version_negative", "version", -1, "-1")
    typed("version_string", "version", "1")
    bad("version_fraction", "version", 1.5, "1.5")
    bad("version_huge", "version", HUGE, "1e+308")
    bad("seed_negative", "seed", -1, "-1")
    bad("seed_fraction", "seed", 1.5, "1.5")
    typed("seed_string", "seed", "0")
    bad("seed_huge", "seed", HUGE, "1e+308")
    bad("seed_2_pow_64", "seed", 2**64, "1.84467e+19", note="2^64 does not fit a 64-bit seed")
    island_case("unknown_top_key", set_at(S, "islnd", {}), "islnd")
    island_case("unknown_section", set_at(S, "eroison", {"preset": "rain"}), "eroison")
    island_case("island_missing", delete_at(S, "island"), "island")
    island_case("island_number", set_at(S, "island", 5), "island", "number")
    island_case("island_array", set_at(S, "island", []), "island", "array")
    island_case("island_string", set_at(S, "island", "atoll"), "island", "string")

    # island.center
    bad("center_huge", "island.center", [HUGE, 0], "1e+308", expect_path="island.center[0]")
    bad("center_huge_negative", "island.center", [0, -HUGE], "-1e+308", expect_path="island.center[1]")
    bad("center_beyond_world", "island.center", [2e7, 0], "2e+07", expect_path="island.center[0]")
    bad("center_one_number", "island.center", [0], None, expect_path="island.center")
    bad("center_three_numbers", "island.center", [0, 0, 0], None, expect_path="island.center")
    typed("center_string", "island.center", "origin")
    bad("center_element_string", "island.center", ["0", 0], "string", expect_path="island.center[0]")
    bad(
        "center_outside_rings",
        "island.center",
        [5000, 0],
        "5000",
        note="a centre outside the rings is the user's island.center (the field the user set), not a ring",
    )
    island_case("unknown_island_key", set_at(S, "island.centre", [0, 0]), "island.centre")

    # rings
    island_case("rings_missing", delete_at(S, "island.rings"), "island.rings")
    island_case("rings_number", set_at(S, "island.rings", 5), "island.rings", "number")
    island_case("rings_object", set_at(S, "island.rings", {"island": []}), "island.rings", "object")
    island_case("rings_empty", set_at(S, "island.rings", []), "island.rings")
    four = copy.deepcopy(S)
    del four["island"]["rings"][4]
    island_case("rings_abyss_missing", four, "island.rings", "abyss")
    six = copy.deepcopy(S)
    six["island"]["rings"].append(copy.deepcopy(six["island"]["rings"][1]))
    island_case("rings_beach_twice", six, "island.rings[5].region", "beach")
    bad("ring_region_unknown", "island.rings[1].region", "coral", "coral")
    typed("ring_region_number", "island.rings[1].region", 5)
    island_case("ring_region_missing", delete_at(S, "island.rings[1].region"), "island.rings[1].region")
    typed("ring_number", "island.rings[2]", 7)
    island_case("ring_unknown_key", set_at(S, "island.rings[0].colour", "red"), "island.rings[0].colour")
    island_case("ring_points_missing", delete_at(S, "island.rings[2].points"), "island.rings[2].points")
    typed("ring_points_number", "island.rings[2].points", 5)
    typed("ring_points_object", "island.rings[2].points", {"x": 1})
    bad("ring_points_empty", "island.rings[2].points", [], None)
    bad("ring_points_two", "island.rings[2].points", [[0, 1000], [1000, 0]], None)
    bad("ring_point_triple", "island.rings[0].points[4]", [1, 2, 3], None)
    bad("ring_point_number", "island.rings[0].points[4]", 12, "number")
    bad("ring_point_string", "island.rings[0].points[4][0]", "400", "string")
    bad("ring_point_null", "island.rings[0].points[4][1]", None, "null")
    bad("ring_point_huge_x", "island.rings[0].points[4][0]", HUGE, "1e+308")
    bad("ring_point_huge_negative_y", "island.rings[3].points[7][1]", -HUGE, "-1e+308")
    bad("ring_point_beyond_world", "island.rings[4].points[0][0]", 2e7, "2e+07")
    ring0 = get_at(S, "island.rings[0].points")
    bad("ring_points_repeated", "island.rings[0].points", [ring0[0]] * 50, None)
    bad(
        "ring_points_collinear",
        "island.rings[0].points",
        [[x, 0] for x in range(-400, 401, 20)],
        None,
        expect_path=["island.rings[0]", "island.rings[0].points"],
        note="zero extent across the ring: a shape error of the ring",
    )
    bad("ring_points_all_zero", "island.rings[0].points", [[0, 0]] * 5, None)
    typed("ring_closed_string", "island.rings[0].closed", "yes")
    typed("ring_closed_number", "island.rings[0].closed", 1)
    half = get_at(S, "island.rings[1].points")
    half = half[: len(half) // 2]
    open_ring = set_at(S, "island.rings[1].points", half)
    island_case(
        "ring_open",
        set_at(open_ring, "island.rings[1].closed", False),
        ["island.rings[1]", "island.rings[1].points", "island.rings[1].closed"],
    )
    island_case(
        "ring_half_closed",
        set_at(S, "island.rings[1].points", half),
        "island.rings[1]",
        note="a half ring marked closed: its closing edge crosses the island ring",
    )
    # a bow tie: the lagoon ring crosses itself
    lag = get_at(S, "island.rings[2].points")
    bow = [[p[0], p[1] if p[0] < 0 else -p[1]] for p in lag]
    bad("ring_self_crossing", "island.rings[2].points", bow, None, expect_path="island.rings[2]")
    # the lagoon ring dips inside the beach ring on the east side
    dip = [[p[0] * (0.3 if p[0] > 0 else 1.0), p[1]] for p in lag]
    bad("ring_crosses_previous", "island.rings[2].points", dip, None, expect_path="island.rings[2]")
    # the reef ring moved 5 km east: it no longer surrounds the centre
    reef = get_at(S, "island.rings[3].points")
    bad(
        "ring_not_around_center",
        "island.rings[3].points",
        [[p[0] + 5000, p[1]] for p in reef],
        None,
        expect_path="island.rings[3]",
    )
    # beach and abyss swapped: the beach ring is the outermost
    swapped = copy.deepcopy(S)
    r = swapped["island"]["rings"]
    r[1]["points"], r[4]["points"] = r[4]["points"], r[1]["points"]
    island_case(
        "rings_swapped",
        swapped,
        ["island.rings[1]", "island.rings[2]", "island.rings[4]"],
        note="either ring of the first crossing pair",
    )
    # the whole sketch a million times larger: coordinates beyond the world
    big = copy.deepcopy(S)
    for ring in big["island"]["rings"]:
        ring["points"] = [[p[0] * 1e6, p[1] * 1e6] for p in ring["points"]]
    island_case("rings_scaled_1e6", big, "island.rings[0].points", note="coordinates of ~5e8 m")

    # profile
    prof = get_at(S, "island.profile.points")
    island_case("profile_missing", delete_at(S, "island.profile"), "island.profile")
    typed("profile_number", "island.profile", 5)
    typed("profile_array", "island.profile", [[0, 1], [1, 0]])
    island_case("profile_points_missing", set_at(S, "island.profile", {}), "island.profile.points")
    island_case("profile_unknown_key", set_at(S, "island.profile.smooth", True), "island.profile.smooth")
    typed("profile_points_string", "island.profile.points", "0,310 120,270")
    bad("profile_one_point", "island.profile.points", [[0, 310]], None)
    bad("profile_no_points", "island.profile.points", [], None)
    bad("profile_zero_extent", "island.profile.points", [[0, 310], [0, 100], [0, -800]], None)
    bad("profile_same_point", "island.profile.points", [[5, 5], [5, 5]], None)
    back = copy.deepcopy(prof)
    back[8][0] = 100.0
    bad("profile_backwards", "island.profile.points", back, None)
    bad("profile_zigzag", "island.profile.points", [[0, 300], [1000, 0], [0, -100], [2000, -800]], None)
    bad("profile_point_triple", "island.profile.points[2]", [260, 170, 0], None)
    bad("profile_point_huge_s", "island.profile.points[3][0]", HUGE, "1e+308")
    bad("profile_point_huge_z", "island.profile.points[3][1]", HUGE, "1e+308")
    bad("profile_point_huge_negative_z", "island.profile.points[17][1]", -HUGE, "-1e+308")
    bad("profile_point_beyond_world", "island.profile.points[17][0]", 3e7, "3e+07")
    bad("profile_point_bool", "island.profile.points[1][1]", True, "boolean")

    # wind
    typed("wind_number", "island.wind", 5)
    typed("wind_object", "island.wind", {"points": [[0, 0], [1, 1]]})
    typed("wind_stroke_number", "island.wind[0]", 5)
    island_case("wind_unknown_key", set_at(S, "island.wind[0].speed", 3), "island.wind[0].speed")
    island_case("wind_points_missing", delete_at(S, "island.wind[0].points"), "island.wind[0].points")
    typed("wind_points_string", "island.wind[0].points", "east")
    bad("wind_points_empty", "island.wind[0].points", [], None)
    bad("wind_one_point", "island.wind[0].points", [[0, 0]], None)
    bad("wind_repeated_points", "island.wind[1].points", [[600, 1700]] * 10, None)
    bad("wind_point_huge", "island.wind[0].points[1][0]", HUGE, "1e+308")
    bad("wind_point_beyond_world", "island.wind[1].points[2][1]", -2e7, "-2e+07")
    bad("wind_point_triple", "island.wind[0].points[0]", [0, 0, 0], None)
    bad("wind_width_zero", "island.wind[0].width", 0, "0")
    bad("wind_width_negative", "island.wind[0].width", -5, "-5")
    bad("wind_width_huge", "island.wind[0].width", HUGE, "1e+308")
    bad("wind_width_beyond_world", "island.wind[0].width", 3e7, "3e+07")
    typed("wind_width_string", "island.wind[0].width", "wide")
    bad(
        "wind_width_tiny",
        "island.wind[0].width",
        1e-300,
        "1e-300",
        note="length / (width / 4) samples: ~1e304 > 1e6; the error names the width",
    )
    bad(
        "wind_width_too_many_samples",
        "island.wind[0].width",
        0.001,
        "0.001",
        note="a 3.5 km stroke sampled every 0.25 mm: 1.4e7 samples > 1e6",
    )
    long_wind = set_at(S, "island.wind[0].points", [[-9e6, 0], [9e6, 0]])
    island_case(
        "wind_long_stroke_narrow",
        set_at(long_wind, "island.wind[0].width", 10),
        "island.wind[0].width",
        "10",
        note="1.8e7 m / 2.5 m = 7.2e6 samples > 1e6",
    )
    bad(
        "wind_strength_huge",
        "island.wind[0].strength",
        HUGE,
        "1e+308",
        note="strength is a displacement in metres: a length, <= 2e7 m",
    )
    typed("wind_strength_string", "island.wind[0].strength", "strong")

    # resistance, water level, subsidence
    typed("resistance_number", "island.resistance", 0.5)
    island_case("resistance_unknown_band", set_at(S, "island.resistance.lagoons", 0.1), "island.resistance.lagoons")
    for band in ("island", "beach", "lagoon", "reef", "fore_reef", "abyss"):
        bad(f"resistance_{band}_above_one", f"island.resistance.{band}", 1.5, "1.5")
    bad("resistance_island_negative", "island.resistance.island", -0.1, "-0.1")
    bad("resistance_reef_huge", "island.resistance.reef", HUGE, "1e+308")
    typed("resistance_beach_string", "island.resistance.beach", "low")
    bad("water_level_huge", "island.water_level", HUGE, "1e+308", note="a height: a coordinate, |v| <= 1e7 m")
    bad("water_level_beyond_world", "island.water_level", -2e7, "-2e+07")
    typed("water_level_string", "island.water_level", "sea")
    typed("water_level_bool", "island.water_level", True)
    bad("subsidence_negative", "island.subsidence", -0.1, "-0.1")
    bad("subsidence_above_one", "island.subsidence", 1.1, "1.1")
    bad("subsidence_huge", "island.subsidence", HUGE, "1e+308")
    typed("subsidence_array", "island.subsidence", [0.3])

    # coral
    typed("coral_number", "island.coral", 1)
    island_case("coral_unknown_key", set_at(S, "island.coral.depth", 3), "island.coral.depth")
    typed("coral_enabled_string", "island.coral.enabled", "yes")
    typed("coral_enabled_number", "island.coral.enabled", 1)
    bad("coral_lagoon_depth_negative", "island.coral.lagoon_depth", -1, "-1")
    bad("coral_lagoon_depth_huge", "island.coral.lagoon_depth", HUGE, "1e+308")
    typed("coral_lagoon_depth_string", "island.coral.lagoon_depth", "6")
    bad("coral_back_reef_depth_below_photic", "island.coral.back_reef_depth", 31, "31")
    bad("coral_back_reef_depth_negative", "island.coral.back_reef_depth", -2, "-2")
    bad("coral_crest_depth_negative", "island.coral.crest_depth", -3, "-3")
    bad("coral_crest_depth_huge", "island.coral.crest_depth", HUGE, "1e+308")
    bad("coral_photic_depth_negative", "island.coral.photic_depth", -1, "-1")
    bad("coral_photic_depth_1e5", "island.coral.photic_depth", 1e5, "100000")
    bad("coral_photic_depth_huge", "island.coral.photic_depth", HUGE, "1e+308")
    bad("coral_crest_start_zero", "island.coral.crest_start", 0, "0")
    bad("coral_crest_start_one", "island.coral.crest_start", 1, "1")
    bad("coral_crest_start_negative", "island.coral.crest_start", -0.5, "-0.5")
    bad("coral_smoothness_zero", "island.coral.smoothness", 0, "0")
    bad("coral_smoothness_negative", "island.coral.smoothness", -1, "-1")
    bad("coral_smoothness_1e7", "island.coral.smoothness", 1e7, "1e+07")
    typed("coral_smoothness_object", "island.coral.smoothness", {})

    # grid
    typed("grid_number", "island.grid", 64)
    island_case("grid_unknown_key", set_at(S, "island.grid.spacing", 10), "island.grid.spacing")
    for name, v in (("1", 1), ("0", 0), ("negative", -5), ("8193", 8193), ("100000", 100000)):
        bad(f"grid_resolution_{name}", "island.grid.resolution", v, g(v))
    bad("grid_resolution_int_overflow", "island.grid.resolution", 2**31, "2.14748e+09")
    bad("grid_resolution_huge", "island.grid.resolution", HUGE, "1e+308")
    bad("grid_resolution_fraction", "island.grid.resolution", 64.5, "64.5")
    typed("grid_resolution_string", "island.grid.resolution", "64")
    bad("grid_resolution_one_element", "island.grid.resolution", [64], None)
    bad("grid_resolution_three_elements", "island.grid.resolution", [64, 64, 64], None)
    bad("grid_resolution_pair_1", "island.grid.resolution", [1, 64], "1", expect_path="island.grid.resolution[0]")
    bad("grid_resolution_pair_huge", "island.grid.resolution", [64, 10000], "10000", expect_path="island.grid.resolution[1]")
    bad("grid_resolution_pair_fraction", "island.grid.resolution", [64.5, 64], "64.5", expect_path="island.grid.resolution[0]")
    bad("grid_resolution_pair_negative", "island.grid.resolution", [64, -64], "-64", expect_path="island.grid.resolution[1]")
    bad(
        "grid_resolution_pair_2_pow_32",
        "island.grid.resolution",
        [2**32, 2],
        "4.29497e+09",
        expect_path="island.grid.resolution[0]",
    )
    bad("grid_size_zero", "island.grid.size", 0, "0")
    bad("grid_size_negative", "island.grid.size", -10, "-10")
    bad("grid_size_huge", "island.grid.size", HUGE, "1e+308")
    bad("grid_size_beyond_world", "island.grid.size", 3e7, "3e+07")
    bad("grid_size_pair_zero", "island.grid.size", [100, 0], "0", expect_path="island.grid.size[1]")
    bad("grid_size_pair_huge", "island.grid.size", [HUGE, 100], "1e+308", expect_path="island.grid.size[0]")
    typed("grid_size_string", "island.grid.size", "big")
    bad("grid_size_triple", "island.grid.size", [1, 2, 3], None)
    bad("grid_center_huge", "island.grid.center", [HUGE, 0], "1e+308", expect_path="island.grid.center[0]")
    bad("grid_center_beyond_world", "island.grid.center", [0, -2e7], "-2e+07", expect_path="island.grid.center[1]")
    typed("grid_center_string", "island.grid.center", "middle")
    bad("grid_center_one_number", "island.grid.center", [0], None)


def validate_cases(S):
    """A selection of island cases through `atoll validate` and atoll.validate_scene."""
    picks = [
        ("grid_center_huge", set_at(S, "island.grid.center", [HUGE, 0]), "island.grid.center[0]", "1e+308"),
        ("grid_resolution_0", set_at(S, "island.grid.resolution", 0), "island.grid.resolution", "0"),
        ("grid_resolution_100000", set_at(S, "island.grid.resolution", 100000), "island.grid.resolution", "100000"),
        ("grid_size_huge", set_at(S, "island.grid.size", HUGE), "island.grid.size", "1e+308"),
        ("center_huge", set_at(S, "island.center", [HUGE, 0]), "island.center[0]", "1e+308"),
        ("ring_point_huge_x", set_at(S, "island.rings[0].points[4][0]", HUGE), "island.rings[0].points[4][0]", "1e+308"),
        ("ring_points_two", set_at(S, "island.rings[2].points", [[0, 1000], [1000, 0]]), "island.rings[2].points", None),
        ("profile_point_huge_z", set_at(S, "island.profile.points[3][1]", HUGE), "island.profile.points[3][1]", "1e+308"),
        ("profile_backwards", set_at(S, "island.profile.points[8][0]", 100.0), "island.profile.points", None),
        ("wind_one_point", set_at(S, "island.wind[0].points", [[0, 0]]), "island.wind[0].points", None),
        ("wind_width_too_many_samples", set_at(S, "island.wind[0].width", 0.001), "island.wind[0].width", "0.001"),
        ("wind_point_huge", set_at(S, "island.wind[0].points[1][0]", HUGE), "island.wind[0].points[1][0]", "1e+308"),
        ("wind_strength_huge", set_at(S, "island.wind[0].strength", HUGE), "island.wind[0].strength", "1e+308"),
        ("water_level_huge", set_at(S, "island.water_level", HUGE), "island.water_level", "1e+308"),
        ("coral_smoothness_zero", set_at(S, "island.coral.smoothness", 0), "island.coral.smoothness", "0"),
        ("unknown_section", set_at(S, "eroison", {}), "eroison", None),
        ("unknown_grid_key", set_at(S, "island.grid.spacing", 1), "island.grid.spacing", None),
        ("island_number", set_at(S, "island", 5), "island", "number"),
        ("version_3", set_at(S, "version", 3), "version", "3"),
        ("seed_negative", set_at(S, "seed", -1), "seed", "-1"),
    ]
    for name, doc, path, value in picks:
        add(f"validate/{name}.json", doc, run=["validate"], path=path, value=value, python="validate_scene")
    # `atoll validate` builds what an erosion run needs (terrain, emitter, flows) without a particle:
    # what the run would refuse, validate refuses too.
    E = erosion_base()
    stroke = {"kind": "strokes", "strokes": [{"points": [[0, 0, 10], [10, 2147483647, 10]], "width": 5}]}
    erosion_picks = [
        ("erosion_cells_100000", set_at(E, "erosion.terrain.cells", [100000, 24]), "erosion.terrain.cells[0]", "100000"),
        ("erosion_cell_size_huge", set_at(E, "erosion.terrain.cell_size", HUGE), "erosion.terrain.cell_size", "1e+308"),
        (
            "erosion_source_jitter_negative",
            set_at(E, "erosion.emitter", {"kind": "source", "position": [5, 5], "jitter": -1}),
            "erosion.emitter.jitter",
            "-1",
        ),
        (
            "erosion_fluid_cells_2000",
            set_at(E, "erosion.flow", {"water": {"kind": "stable_fluids", "inflow": [1, 0, 0], "cells": [2000, 2000, 200]}}),
            "erosion.flow.water.cells[0]",
            "2000",
        ),
        (
            "erosion_air_stroke_far",
            set_at(E, "erosion.flow", {"air": stroke}),
            "erosion.flow.air.strokes[0].points[1][1]",
            "2.14748e+09",
        ),
        (
            "erosion_contact_work",
            set_at(erosion_base("wind", particles=100000, iterations=10), "erosion.particle", {"radius": 5.0}),
            "erosion.particle.radius",
            "5",
        ),
    ]
    for name, doc, path, value in erosion_picks:
        add(f"validate/{name}.json", doc, run=["validate"], path=path, value=value, python=None)


def erosion_cases(S):
    def bad(name, path, v, value=None, preset="rain", **kw):
        doc = set_at(erosion_base(preset), path, v)
        erosion_case(name, doc, kw.pop("expect_path", path), value, **kw)

    def typed(name, path, v, preset="rain", **kw):
        bad(name, path, v, type_name(v), preset=preset, **kw)

    # the section
    erosion_case("erosion_number", {"erosion": 5}, "erosion", "number")
    erosion_case("erosion_array", {"erosion": [{"preset": "rain"}]}, "erosion", "array")
    erosion_case("erosion_string", {"erosion": "rain"}, "erosion", "string")
    erosion_case("unknown_key", set_at(erosion_base(), "erosion.particel", {"radius": 1}), "erosion.particel")
    erosion_case(
        "unknown_section",
        set_at(erosion_base(), "eroison", {"preset": "rain"}),
        "eroison",
        note="a misspelt section next to a valid one must not pass silently",
    )
    erosion_case("top_level_array", [erosion_base()], None, "array", contains=["object"], python_arg="text")
    bad("preset_unknown", "erosion.preset", "nosuch", "nosuch")
    bad("preset_empty", "erosion.preset", "", None)
    typed("preset_number", "erosion.preset", 5)
    typed("preset_null", "erosion.preset", None, note="null means the default elsewhere; a preset name of null is a wrong type")
    # with an island section: the island's errors come first, named as in the island reader
    isl = set_at(S, "island.water_level", HUGE)
    isl["erosion"] = erosion_base(terrain={"initial": "island", "cells": [24, 24]})["erosion"]
    erosion_case(
        "island_terrain_bad_island",
        isl,
        "island.water_level",
        "1e+308",
        note="a scene with island and erosion sections, terrain.initial = island",
    )
    isl2 = copy.deepcopy(S)
    isl2["erosion"] = erosion_base(terrain={"initial": "island"}, particles=-5)["erosion"]
    erosion_case("island_terrain_bad_particles", isl2, "erosion.particles", "-5")

    # counts
    # 0 particles or 0 iterations is a valid control run (the terrain as built), not a bad input
    for name, v in (("negative", -5), ("2e6", 2000000)):
        bad(f"particles_{name}", "erosion.particles", v, g(v))
    bad("particles_int_overflow", "erosion.particles", 2**31, "2.14748e+09")
    bad("particles_huge", "erosion.particles", HUGE, "1e+308")
    bad("particles_fraction", "erosion.particles", 10.5, "10.5")
    typed("particles_string", "erosion.particles", "10")
    typed("particles_bool", "erosion.particles", True)
    for name, v in (("negative", -1), ("20000", 20000)):
        bad(f"iterations_{name}", "erosion.iterations", v, g(v))
    bad("iterations_fraction", "erosion.iterations", 1.5, "1.5")
    typed("iterations_string", "erosion.iterations", "1")
    erosion_case(
        "particles_times_iterations",
        set_at(erosion_base(particles=1000000), "erosion.iterations", 11),
        ["erosion.particles", "erosion.iterations"],
        note="1.1e7 particles in all > 1e7",
    )
    erosion_case(
        "particles_times_iterations_2",
        set_at(erosion_base(particles=10000), "erosion.iterations", 10000),
        ["erosion.particles", "erosion.iterations"],
        note="1e8 particles in all > 1e7",
    )
    for name, v in (("zero", 0), ("negative", -1), ("100001", 100001)):
        bad(f"max_steps_{name}", "erosion.max_steps", v, g(v))
    bad("max_steps_fraction", "erosion.max_steps", 2.5, "2.5")
    for name, v in (("zero", 0), ("negative", -3), ("100001", 100001)):
        bad(f"max_bounces_{name}", "erosion.max_bounces", v, g(v))
    for name, v in (("negative", -1), ("100001", 100001)):
        bad(f"record_trajectories_{name}", "erosion.record_trajectories", v, g(v))
    typed("record_trajectories_string", "erosion.record_trajectories", "all")
    bad("seed_negative", "erosion.seed", -1, "-1")
    bad("seed_fraction", "erosion.seed", 1.5, "1.5")
    typed("seed_string", "erosion.seed", "0")
    typed("deposit_on_settle_number", "erosion.deposit_on_settle", 1)
    typed("deposit_on_settle_string", "erosion.deposit_on_settle", "true")

    # scalars
    for name, v in (("zero", 0), ("negative", -0.1), ("huge", HUGE), ("101", 101)):
        bad(f"time_step_{name}", "erosion.time_step", v, g(v))
    typed("time_step_string", "erosion.time_step", "0.05")
    bad("rest_speed_negative", "erosion.rest_speed", -1, "-1")
    typed("rest_speed_string", "erosion.rest_speed", "slow")
    bad("gravity_negative", "erosion.gravity", -9.81, "-9.81")
    typed("gravity_string", "erosion.gravity", "9.81")
    bad("water_level_huge", "erosion.water_level", HUGE, "1e+308", note="a height: a coordinate, |v| <= 1e7 m")
    bad("water_level_beyond_world", "erosion.water_level", -2e7, "-2e+07")
    typed("water_level_string", "erosion.water_level", "sea")

    # the particle
    typed("particle_number", "erosion.particle", 5)
    typed("particle_array", "erosion.particle", [20.0])
    bad("particle_unknown_key", "erosion.particle.size", 3, None)
    for name, v in (("zero", 0), ("negative", -1), ("huge", HUGE), ("beyond_world", 3e7)):
        bad(f"particle_radius_{name}", "erosion.particle.radius", v, g(v))
    typed("particle_radius_string", "erosion.particle.radius", "20")
    bad("particle_radius_max_negative", "erosion.particle.radius_max", -1, "-1")
    bad("particle_radius_max_huge", "erosion.particle.radius_max", HUGE, "1e+308")
    bad("particle_density_zero", "erosion.particle.density", 0, "0")
    bad("particle_density_negative", "erosion.particle.density", -1000, "-1000")
    bad("particle_grain_radius_zero", "erosion.particle.grain_radius", 0, "0")
    bad("particle_grain_radius_negative", "erosion.particle.grain_radius", -1e-4, "-0.0001")
    bad("particle_grain_radius_huge", "erosion.particle.grain_radius", HUGE, "1e+308")
    bad("particle_capacity_negative", "erosion.particle.capacity", -1, "-1")
    bad("particle_initial_load_negative", "erosion.particle.initial_load", -0.1, "-0.1")
    bad("particle_initial_load_above_one", "erosion.particle.initial_load", 1.5, "1.5")
    bad("particle_restitution_negative", "erosion.particle.restitution", -0.1, "-0.1")
    bad("particle_restitution_five", "erosion.particle.restitution", 5.0, "5", note="the thesis' volcano value")
    bad("particle_erosion_negative", "erosion.particle.erosion", -1, "-1")
    bad("particle_deposition_negative", "erosion.particle.deposition", -1, "-1")
    bad("particle_critical_shear_negative", "erosion.particle.critical_shear", -1, "-1")
    bad("particle_shear_exponent_above_one", "erosion.particle.shear_exponent", 1.5, "1.5")
    bad("particle_shear_exponent_negative", "erosion.particle.shear_exponent", -0.5, "-0.5")
    bad("particle_flow_coupling_above_one", "erosion.particle.flow_coupling", 1.5, "1.5")
    bad("particle_flow_coupling_negative", "erosion.particle.flow_coupling", -1, "-1")
    typed("particle_erosion_bool", "erosion.particle.erosion", False)

    # media
    for medium, preset in (("air", "wind"), ("water", "coastal")):
        bad(f"{medium}_density_zero", f"erosion.{medium}.density", 0, "0", preset=preset)
        bad(f"{medium}_density_negative", f"erosion.{medium}.density", -1, "-1", preset=preset)
        bad(f"{medium}_viscosity_zero", f"erosion.{medium}.viscosity", 0, "0", preset=preset)
        bad(f"{medium}_viscosity_negative", f"erosion.{medium}.viscosity", -1e-3, "-0.001", preset=preset)
        bad(f"{medium}_drag_negative", f"erosion.{medium}.drag", -1, "-1", preset=preset)
        bad(f"{medium}_unknown_key", f"erosion.{medium}.temperature", 20, None, preset=preset)
        typed(f"{medium}_string", f"erosion.{medium}", "thin", preset=preset)

    # terrain
    typed("terrain_number", "erosion.terrain", 5)
    typed("terrain_string", "erosion.terrain", "mountains")
    bad("terrain_unknown_key", "erosion.terrain.size", 100, None)
    bad("terrain_representation_unknown", "erosion.terrain.representation", "point_cloud", "point_cloud")
    typed("terrain_representation_number", "erosion.terrain.representation", 5)
    bad("terrain_initial_unknown", "erosion.terrain.initial", "glacier", "glacier")
    bad("terrain_initial_voxel_kind_on_height_field", "erosion.terrain.initial", "cliff", "cliff")
    typed("terrain_initial_number", "erosion.terrain.initial", 3)
    bad("terrain_implicit_voxel_kind", "erosion.terrain.initial", "tunnel", "tunnel", preset="meanders")
    for name, v, p, val in (
        ("first_1", [1, 24], "erosion.terrain.cells[0]", "1"),
        ("first_0", [0, 24], "erosion.terrain.cells[0]", "0"),
        ("negative", [24, -5], "erosion.terrain.cells[1]", "-5"),
        ("fraction", [24.5, 24], "erosion.terrain.cells[0]", "24.5"),
        ("string_element", ["24", 24], "erosion.terrain.cells[0]", "string"),
        ("huge_element", [HUGE, 24], "erosion.terrain.cells[0]", "1e+308"),
        ("one", [24], "erosion.terrain.cells", None),
        ("four", [24, 24, 24, 24], "erosion.terrain.cells", None),
        ("number", 24, "erosion.terrain.cells", "number"),
    ):
        bad(f"terrain_cells_{name}", "erosion.terrain.cells", v, val, expect_path=p)
    bad(
        "terrain_cells_1e10",
        "erosion.terrain.cells",
        [100000, 100000],
        None,
        note="1e10 height samples (40 GB): refused before allocating (memory estimate names the field)",
    )
    bad("terrain_cells_layered_1e10", "erosion.terrain.cells", [100000, 100000], None, note="a layered stack of 1e10 columns")
    d = set_at(erosion_base(), "erosion.terrain.representation", "layered")
    erosion_case("terrain_layered_cells_1e10", set_at(d, "erosion.terrain.cells", [100000, 100000]), "erosion.terrain.cells")
    erosion_case(
        "terrain_layered_sand_negative", set_at(d, "erosion.terrain.sand_thickness", -1), "erosion.terrain.sand_thickness", "-1"
    )
    erosion_case(
        "terrain_layered_sand_huge", set_at(d, "erosion.terrain.sand_thickness", HUGE), "erosion.terrain.sand_thickness", "1e+308"
    )
    bad(
        "terrain_density_voxels_2_pow_28",
        "erosion.terrain.cells",
        [1024, 1024, 256],
        None,
        preset="coastal",
        note="2^28 voxels > 2^27",
    )
    bad(
        "terrain_binary_voxels_too_many",
        "erosion.terrain.cells",
        [600, 600, 600],
        None,
        preset="karst",
        note="2.16e8 voxels > 2^27",
    )
    d = set_at(erosion_base(), "erosion.terrain.representation", "density_voxels")
    erosion_case(
        "terrain_voxelised_height_too_many",
        set_at(d, "erosion.terrain.cells", [8192, 8192]),
        "erosion.terrain.cells",
        note="mountains voxelised into density voxels: 2^26 columns x tens of layers > 2^27 voxels",
    )
    for name, v in (("zero", 0), ("negative", -1), ("huge", HUGE), ("beyond_world", 3e7)):
        bad(f"terrain_cell_size_{name}", "erosion.terrain.cell_size", v, g(v))
    typed("terrain_cell_size_string", "erosion.terrain.cell_size", "20")
    bad(
        "terrain_extent_beyond_world",
        "erosion.terrain.cell_size",
        1e6,
        "1e+06",
        note="24 cells of 1e6 m: the terrain spans 2.4e7 m, coordinates beyond 1e7 m",
    )
    bad("terrain_voxel_cell_size_huge", "erosion.terrain.cell_size", HUGE, "1e+308", preset="coastal")
    d = set_at(erosion_base(), "erosion.terrain.representation", "mesh")
    erosion_case("terrain_mesh_number", set_at(d, "erosion.terrain.mesh", 5), "erosion.terrain.mesh", "number")
    erosion_case(
        "terrain_mesh_missing_file",
        set_at(d, "erosion.terrain.mesh", "nosuch.ply"),
        "erosion.terrain.mesh",
        "nosuch.ply",
        exit=1,
        rewrite=["erosion.terrain.mesh"],
    )

    # emitters
    typed("emitter_number", "erosion.emitter", 5)
    typed("emitter_array", "erosion.emitter", [{"kind": "rain"}])
    bad("emitter_kind_unknown", "erosion.emitter", {"kind": "hail"}, "hail", expect_path="erosion.emitter.kind")
    bad("emitter_kind_number", "erosion.emitter", {"kind": 1}, "number", expect_path="erosion.emitter.kind")
    bad("emitter_rain_unknown_key", "erosion.emitter.rate", 3, None)
    bad("emitter_rain_area_one_corner", "erosion.emitter.area", [[0, 0]], None)
    bad(
        "emitter_rain_area_huge",
        "erosion.emitter.area",
        [[0, 0], [HUGE, 100]],
        "1e+308",
        expect_path="erosion.emitter.area[1][0]",
    )
    bad(
        "emitter_rain_area_beyond_world",
        "erosion.emitter.area",
        [[-2e7, 0], [100, 100]],
        "-2e+07",
        expect_path="erosion.emitter.area[0][0]",
    )
    bad("emitter_rain_area_inverted", "erosion.emitter.area", [[400, 400], [0, 0]], None)
    bad("emitter_rain_area_zero_width", "erosion.emitter.area", [[100, 0], [100, 400]], None)
    typed("emitter_rain_area_string", "erosion.emitter.area", "all")
    bad(
        "emitter_rain_area_corner_triple",
        "erosion.emitter.area",
        [[0, 0, 0], [100, 100]],
        None,
        expect_path="erosion.emitter.area[0]",
    )
    bad("emitter_rain_altitude_huge", "erosion.emitter.altitude", HUGE, "1e+308")
    typed("emitter_rain_altitude_string", "erosion.emitter.altitude", "high")
    bad("emitter_rain_height_above_water_huge", "erosion.emitter.height_above_water", HUGE, "1e+308")
    bad("emitter_rain_velocity_pair", "erosion.emitter.velocity", [0, 0], None)
    bad(
        "emitter_rain_velocity_string",
        "erosion.emitter.velocity",
        ["0", 0, 0],
        "string",
        expect_path="erosion.emitter.velocity[0]",
    )

    def src(**kw):
        e = {"kind": "source", "position": [240, 240]}
        e.update(kw)
        return e

    bad("emitter_source_position_missing", "erosion.emitter", {"kind": "source"}, None, expect_path="erosion.emitter.position")
    bad(
        "emitter_source_position_huge",
        "erosion.emitter",
        src(position=[HUGE, 0]),
        "1e+308",
        expect_path="erosion.emitter.position[0]",
    )
    bad(
        "emitter_source_position_z_huge",
        "erosion.emitter",
        src(position=[0, 0, HUGE]),
        "1e+308",
        expect_path="erosion.emitter.position[2]",
    )
    bad(
        "emitter_source_position_beyond_world",
        "erosion.emitter",
        src(position=[0, 2e7]),
        "2e+07",
        expect_path="erosion.emitter.position[1]",
    )
    bad("emitter_source_position_one", "erosion.emitter", src(position=[1]), None, expect_path="erosion.emitter.position")
    bad(
        "emitter_source_position_string",
        "erosion.emitter",
        src(position="spring"),
        "string",
        expect_path="erosion.emitter.position",
    )
    bad("emitter_source_jitter_negative", "erosion.emitter", src(jitter=-1), "-1", expect_path="erosion.emitter.jitter")
    bad("emitter_source_jitter_huge", "erosion.emitter", src(jitter=HUGE), "1e+308", expect_path="erosion.emitter.jitter")
    bad(
        "emitter_source_above_ground_huge",
        "erosion.emitter",
        src(above_ground=HUGE),
        "1e+308",
        expect_path="erosion.emitter.above_ground",
    )
    bad(
        "emitter_source_spread_negative",
        "erosion.emitter",
        src(above_ground=1, spread=-1),
        "-1",
        expect_path="erosion.emitter.spread",
    )
    bad(
        "emitter_source_spread_string",
        "erosion.emitter",
        src(above_ground=1, spread="wide"),
        "string",
        expect_path="erosion.emitter.spread",
    )
    bad("emitter_source_unknown_key", "erosion.emitter", src(rate=3), None, expect_path="erosion.emitter.rate")
    bad("emitter_source_jitter_on_river", "erosion.emitter.jitter", -5, "-5", preset="river")
    bad("emitter_source_spread_on_volcano", "erosion.emitter.spread", -90, "-90", preset="volcano")
    bad("emitter_coast_band_negative", "erosion.emitter.band", -1, "-1", preset="coastal")
    bad("emitter_coast_band_huge", "erosion.emitter.band", HUGE, "1e+308", preset="coastal")
    typed("emitter_coast_speed_string", "erosion.emitter.speed", "fast", preset="coastal")
    bad("emitter_coast_unknown_key", "erosion.emitter.height", 3, None, preset="coastal")
    bad("emitter_surface_offset_huge", "erosion.emitter.offset", HUGE, "1e+308", preset="underwater")
    typed("emitter_surface_normal_speed_string", "erosion.emitter.normal_speed", "fast", preset="underwater")
    bad("emitter_surface_unknown_key", "erosion.emitter.depth", 3, None, preset="underwater")

    def stroke(**kw):
        e = {"kind": "stroke", "points": [[10, 10, 100], [400, 400, 100]]}
        e.update(kw)
        return e

    bad("emitter_stroke_points_missing", "erosion.emitter", {"kind": "stroke"}, None, expect_path="erosion.emitter.points")
    bad("emitter_stroke_points_empty", "erosion.emitter", stroke(points=[]), None, expect_path="erosion.emitter.points")
    bad("emitter_stroke_one_point", "erosion.emitter", stroke(points=[[10, 10, 100]]), None, expect_path="erosion.emitter.points")
    bad(
        "emitter_stroke_repeated_points",
        "erosion.emitter",
        stroke(points=[[10, 10, 100]] * 5),
        None,
        expect_path="erosion.emitter.points",
    )
    bad(
        "emitter_stroke_point_pair",
        "erosion.emitter",
        stroke(points=[[10, 10], [400, 400, 100]]),
        None,
        expect_path="erosion.emitter.points[0]",
    )
    bad(
        "emitter_stroke_point_huge",
        "erosion.emitter",
        stroke(points=[[10, 10, 100], [HUGE, 400, 100]]),
        "1e+308",
        expect_path="erosion.emitter.points[1][0]",
    )
    bad("emitter_stroke_jitter_negative", "erosion.emitter", stroke(jitter=-1), "-1", expect_path="erosion.emitter.jitter")
    bad(
        "emitter_stroke_tangent_speed_string",
        "erosion.emitter",
        stroke(tangent_speed="x"),
        "string",
        expect_path="erosion.emitter.tangent_speed",
    )

    # flows
    typed("flow_number", "erosion.flow", 5)
    typed("flow_array", "erosion.flow", [])
    bad("flow_unknown_medium", "erosion.flow.wind", {"kind": "none"}, None)
    typed("flow_air_number", "erosion.flow.air", 5)
    bad(
        "flow_air_key_of_another_kind",
        "erosion.flow.air",
        {"velocity": [1, 0, 0]},
        None,
        expect_path="erosion.flow.air.velocity",
        note="merged into the preset's air flow of kind none, which has no velocity",
    )
    bad("flow_air_kind_unknown", "erosion.flow.air", {"kind": "tornado"}, "tornado", expect_path="erosion.flow.air.kind")
    bad("flow_none_unknown_key", "erosion.flow.air", {"kind": "none", "speed": 1}, None, expect_path="erosion.flow.air.speed")
    bad(
        "flow_refresh_every_negative",
        "erosion.flow.air",
        {"kind": "uniform", "velocity": [1, 0, 0], "refresh_every": -1},
        "-1",
        expect_path="erosion.flow.air.refresh_every",
    )
    bad(
        "flow_refresh_every_fraction",
        "erosion.flow.air",
        {"kind": "uniform", "velocity": [1, 0, 0], "refresh_every": 1.5},
        "1.5",
        expect_path="erosion.flow.air.refresh_every",
    )
    bad("flow_uniform_velocity_missing", "erosion.flow.air", {"kind": "uniform"}, None, expect_path="erosion.flow.air.velocity")
    bad(
        "flow_uniform_velocity_pair",
        "erosion.flow.air",
        {"kind": "uniform", "velocity": [1, 0]},
        None,
        expect_path="erosion.flow.air.velocity",
    )
    bad(
        "flow_uniform_velocity_string",
        "erosion.flow.water",
        {"kind": "uniform", "velocity": [1, "0", 0]},
        "string",
        expect_path="erosion.flow.water.velocity[1]",
    )
    bad(
        "flow_meander_wavenumber_string",
        "erosion.flow.air",
        {"kind": "meander", "wavenumber": "one"},
        "string",
        expect_path="erosion.flow.air.wavenumber",
    )
    bad(
        "flow_meander_unknown_key",
        "erosion.flow.air",
        {"kind": "meander", "phase": 1},
        None,
        expect_path="erosion.flow.air.phase",
    )

    line = [[0, 240, 50], [480, 240, 50]]

    def strokes(**kw):
        s = {"points": line, "width": 50, "speed": 2}
        s.update(kw)
        return {"kind": "strokes", "strokes": [s]}

    sp = "erosion.flow.air.strokes[0]"
    bad("flow_strokes_missing", "erosion.flow.air", {"kind": "strokes"}, None, expect_path="erosion.flow.air.strokes")
    bad(
        "flow_strokes_number",
        "erosion.flow.air",
        {"kind": "strokes", "strokes": 5},
        "number",
        expect_path="erosion.flow.air.strokes",
    )
    bad("flow_stroke_number", "erosion.flow.air", {"kind": "strokes", "strokes": [5]}, "number", expect_path=sp)
    bad(
        "flow_stroke_points_missing",
        "erosion.flow.air",
        {"kind": "strokes", "strokes": [{"width": 5}]},
        None,
        expect_path=sp + ".points",
    )
    bad("flow_stroke_one_point", "erosion.flow.air", strokes(points=line[:1]), None, expect_path=sp + ".points")
    bad("flow_stroke_repeated_points", "erosion.flow.air", strokes(points=[line[0]] * 4), None, expect_path=sp + ".points")
    bad("flow_stroke_point_pair", "erosion.flow.air", strokes(points=[[0, 240], [480, 240]]), None, expect_path=sp + ".points[0]")
    bad(
        "flow_stroke_point_huge",
        "erosion.flow.air",
        strokes(points=[[0, 240, 50], [480, 240, 50], [480, HUGE, 50]]),
        "1e+308",
        expect_path=sp + ".points[2][1]",
    )
    bad(
        "flow_stroke_point_beyond_world",
        "erosion.flow.air",
        strokes(points=[[0, 240, 50], [480, 240, 2e7]], width=1000),
        "2e+07",
        expect_path=sp + ".points[1][2]",
    )
    bad("flow_stroke_width_zero", "erosion.flow.air", strokes(width=0), "0", expect_path=sp + ".width")
    bad("flow_stroke_width_negative", "erosion.flow.air", strokes(width=-1), "-1", expect_path=sp + ".width")
    bad("flow_stroke_width_huge", "erosion.flow.air", strokes(width=HUGE), "1e+308", expect_path=sp + ".width")
    bad(
        "flow_stroke_width_tiny",
        "erosion.flow.air",
        strokes(width=1e-6),
        "1e-06",
        expect_path=sp + ".width",
        note="a 480 m stroke of width 1e-6 m: ~2e9 samples at a quarter width",
    )
    bad(
        "flow_stroke_long_narrow",
        "erosion.flow.air",
        strokes(points=[[-9e6, 240, 50], [9e6, 240, 50]], width=1),
        "1",
        expect_path=sp + ".width",
        note="1.8e7 m at 0.25 m spacing: 7.2e7 samples",
    )
    bad("flow_stroke_speed_string", "erosion.flow.air", strokes(speed="fast"), "string", expect_path=sp + ".speed")
    bad("flow_stroke_unknown_key", "erosion.flow.air", strokes(colour=1), None, expect_path=sp + ".colour")
    bad(
        "flow_strokes_vertical_width_negative",
        "erosion.flow.air",
        dict(strokes(), vertical_width=-1),
        "-1",
        expect_path="erosion.flow.air.vertical_width",
    )
    wp = "erosion.flow.air"
    bad("flow_wind_direction_zero", wp + ".direction", [0, 0], None, preset="wind")
    bad("flow_wind_direction_one", wp + ".direction", [1], None, preset="wind")
    bad(
        "flow_wind_direction_huge",
        wp + ".direction",
        [HUGE, 0],
        "1e+308",
        preset="wind",
        expect_path=wp + ".direction[0]",
        note="normalising a 1e308 direction overflows; a direction is a coordinate pair, |v| <= 1e7",
    )
    typed("flow_wind_speed_string", wp + ".speed", "fast", preset="wind")
    bad("flow_wind_venturi_negative", wp + ".venturi", -1, "-1", preset="wind")
    bad("flow_wind_scales_empty", wp + ".scales", [], None, preset="wind")
    bad("flow_wind_scale_number", wp + ".scales", [5], "number", preset="wind", expect_path=wp + ".scales[0]")
    bad(
        "flow_wind_scale_radius_missing",
        wp + ".scales",
        [{"weight": 1, "deviation": 1}],
        None,
        preset="wind",
        expect_path=wp + ".scales[0].radius",
    )
    for name, v in (("zero", 0), ("negative", -1), ("huge", HUGE), ("beyond_world", 3e7)):
        bad(
            f"flow_wind_scale_radius_{name}",
            wp + ".scales",
            [{"radius": v, "weight": 1, "deviation": 1}],
            g(v),
            preset="wind",
            expect_path=wp + ".scales[0].radius",
        )
    bad(
        "flow_wind_scale_weight_string",
        wp + ".scales",
        [{"radius": 50, "weight": "x", "deviation": 1}],
        "string",
        preset="wind",
        expect_path=wp + ".scales[0].weight",
    )
    bad(
        "flow_wind_scale_unknown_key",
        wp + ".scales",
        [{"radius": 50, "weight": 1, "deviation": 1, "angle": 3}],
        None,
        preset="wind",
        expect_path=wp + ".scales[0].angle",
    )
    bad("flow_wind_unknown_key", wp + ".gust", 2, None, preset="wind")
    fp = "erosion.flow.water"
    sf = {"kind": "stable_fluids", "inflow": [1.5, 0, 0], "cells": [16, 16, 4], "steps": 4}
    bad(
        "flow_sf_inflow_missing",
        "erosion.flow.air",
        {k: v for k, v in sf.items() if k != "inflow"},
        None,
        preset="underwater",
        expect_path="erosion.flow.air.inflow",
        note="on the air: a new kind replaces the preset's flow, so no inflow is inherited",
    )
    bad("flow_sf_inflow_vertical", fp, dict(sf, inflow=[0, 0, 1]), None, preset="underwater", expect_path=fp + ".inflow")
    bad("flow_sf_inflow_pair", fp, dict(sf, inflow=[1, 0]), None, preset="underwater", expect_path=fp + ".inflow")
    for name, cells, p, val in (
        ("side_1", [1, 16, 4], "[0]", "1"),
        ("side_0", [16, 0, 4], "[1]", "0"),
        ("side_negative", [16, 16, -4], "[2]", "-4"),
        ("side_300", [300, 16, 4], "[0]", "300"),
        ("fraction", [16.5, 16, 4], "[0]", "16.5"),
    ):
        bad(f"flow_sf_cells_{name}", fp, dict(sf, cells=cells), val, preset="underwater", expect_path=fp + ".cells" + p)
    bad(
        "flow_sf_cells_too_many",
        fp,
        dict(sf, cells=[256, 256, 256]),
        None,
        preset="underwater",
        expect_path=fp + ".cells",
        note="2^24 cells > 2^22",
    )
    bad("flow_sf_cells_pair", fp, dict(sf, cells=[16, 16]), None, preset="underwater", expect_path=fp + ".cells")
    for name, v in (("zero", 0), ("negative", -1), ("20000", 20000)):
        bad(f"flow_sf_steps_{name}", fp, dict(sf, steps=v), g(v), preset="underwater", expect_path=fp + ".steps")
    bad("flow_sf_steps_fraction", fp, dict(sf, steps=2.5), "2.5", preset="underwater", expect_path=fp + ".steps")
    bad("flow_sf_unknown_key", fp, dict(sf, viscosity=1), None, preset="underwater", expect_path=fp + ".viscosity")
    vdb = {"kind": "vdb", "path": "nosuch.vdb"}
    bad("flow_vdb_path_missing", fp, {"kind": "vdb"}, None, preset="underwater", expect_path=fp + ".path")
    bad("flow_vdb_path_number", fp, {"kind": "vdb", "path": 5}, "number", preset="underwater", expect_path=fp + ".path")
    bad("flow_vdb_unknown_key", fp, dict(vdb, format="dense"), None, preset="underwater", expect_path=fp + ".format")
    bad(
        "flow_vdb_missing_file",
        fp,
        vdb,
        "nosuch.vdb",
        preset="underwater",
        expect_path=fp + ".path",
        exit=1,
        rewrite=[fp + ".path"],
    )


class Text(str):
    """A str whose replace() insists on finding what it replaces (a case must not silently be the base)."""

    def replace(self, old, new, *args):
        assert old in self, old
        return Text(str.replace(self, old, new, *args))

    def encode(self, *args):
        return Bytes(str.encode(self, *args))


class Bytes(bytes):
    def replace(self, old, new, *args):
        assert old in self, old
        return bytes.replace(self, old, new, *args)


def document_cases(S):
    s_text = Text(json.dumps(S, separators=(",", ":")))
    e_text = Text(json.dumps(erosion_base(), separators=(",", ":")))

    def doc(name, data, run=("island",), python="load_scene", python_arg="path", exit=2, **kw):
        add(f"document/{name}", data, run=list(run), exit=exit, python=python, python_arg=python_arg, **kw)

    invalid = {"contains": ["is not valid JSON", "line"]}
    doc("empty.json", b"", **invalid)
    doc("empty_erode.json", b"", run=["erode"], python=None, **invalid)
    doc("whitespace.json", b" \n\t \n", **invalid)
    doc("truncated.json", s_text[: len(s_text) // 2], **invalid)
    doc("truncated_erode.json", e_text[:-3], run=["erode"], python="erode", python_arg="text", **invalid)
    doc("trailing_garbage.json", s_text + "xyz", **invalid)
    doc("trailing_second_document.json", s_text + "\n{}", **invalid)
    doc("trailing_comma.json", s_text[:-1] + ",}", **invalid)
    doc("comment.json", "// a scene\n" + s_text, **invalid)
    doc("single_quotes.json", s_text.replace('"schema"', "'schema'"), **invalid)
    doc("nan_literal.json", s_text.replace('"water_level":0.0', '"water_level":NaN'), **invalid)
    doc("infinity_literal.json", s_text.replace('"water_level":0.0', '"water_level":-Infinity'), **invalid)
    doc(
        "nan_literal_erode.json",
        e_text.replace('"particles":10', '"particles":NaN'),
        run=["erode"],
        python="erode",
        python_arg="text",
        **invalid,
    )
    doc("control_character_in_string.json", s_text.replace('"atoll.scene"', '"atoll\x01.scene"'), **invalid)
    doc(
        "non_utf8_in_string.json",
        s_text.encode().replace(b'"beach"', b'"be\xffch"'),
        **invalid,
        note="Python's load_scene must give the engine's message, not a UnicodeDecodeError",
    )
    doc("non_utf8_in_key.json", s_text.encode().replace(b'"seed"', b'"se\xc3\x28d"'), **invalid)
    doc("latin1_file.json", s_text.replace('"beach"', '"plage é"').encode("latin-1"), **invalid)
    doc("utf16_file.json", s_text.encode("utf-16"), **invalid)
    doc("non_utf8_erode.json", e_text.encode().replace(b'"rain"', b'"r\xe9in"'), run=["erode"], python=None, **invalid)
    doc("bom_twice.json", b"\xef\xbb\xbf\xef\xbb\xbf" + s_text.encode(), **invalid)
    doc("bom_inside.json", s_text.encode().replace(b'"seed"', b'\xef\xbb\xbf"seed"'), **invalid)
    doc(
        "bom_then_bad_value.json",
        b"\xef\xbb\xbf" + json.dumps(set_at(S, "island.subsidence", 1.5)).encode(),
        path="island.subsidence",
        value="1.5",
        note="a leading BOM is tolerated; the bad value after it is still named",
    )
    doc(
        "bom_then_bad_value_erode.json",
        b"\xef\xbb\xbf" + json.dumps(erosion_base(particles=-5)).encode(),
        run=["erode"],
        python="erode",
        python_arg="text",
        path="erosion.particles",
        value="-5",
    )
    for name, value in (("array", [S]), ("number", 5), ("string", "atoll"), ("null", None), ("true", True)):
        doc(
            f"top_level_{name}.json",
            json.dumps(value),
            contains=["object", type_name(value)],
            python="generate_island",
            python_arg="text",
        )
    doc(
        "top_level_array_erode.json",
        json.dumps([erosion_base()]),
        run=["erode"],
        python="erode",
        python_arg="text",
        contains=["object", "array"],
    )
    doc(
        "duplicate_key.json",
        s_text.replace('"water_level":0.0', '"water_level":0.0,"water_level":1.0'),
        path="island.water_level",
        note="a duplicate key is an error naming it (nlohmann and Python keep the last silently)",
    )
    doc("duplicate_section.json", s_text[:-1] + ',"island":{}}', path="island")
    doc(
        "duplicate_key_erode.json",
        e_text.replace('"particles":10', '"particles":10,"particles":20'),
        run=["erode"],
        python="erode",
        python_arg="text",
        path="erosion.particles",
    )
    over = {"contains": ["line", "column"]}
    doc("number_1e400.json", s_text.replace('"water_level":0.0', '"water_level":1e400'), value="1e400", **over)
    doc("number_minus_1e400.json", s_text.replace('"subsidence":0.3', '"subsidence":-1e400'), value="-1e400", **over)
    doc(
        "number_1e400_erode.json",
        e_text.replace('"particles":10', '"particles":10,"time_step":1e400'),
        run=["erode"],
        python="erode",
        python_arg="text",
        value="1e400",
        **over,
    )
    doc(
        "number_1e400_validate.json",
        s_text.replace('"water_level":0.0', '"water_level":1e400'),
        run=["validate"],
        value="1e400",
        python="validate_scene",
        python_arg="text",
        **over,
    )
    doc(
        "integer_30_digits.json",
        s_text.replace('"resolution":[64,64]', '"resolution":123456789012345678901234567890'),
        path="island.grid.resolution",
        value="1.23457e+29",
    )
    doc(
        "integer_30_digits_erode.json",
        e_text.replace('"particles":10', '"particles":123456789012345678901234567890'),
        run=["erode"],
        python="erode",
        python_arg="text",
        path="erosion.particles",
        value="1.23457e+29",
    )
    deep = 100000
    doc(
        "deep_100000_arrays_unknown_key.json",
        s_text[:-1] + ',"zzz":' + "[" * deep + "]" * deep + "}",
        contains=["64"],
        note="depth limit 64; Python's json cannot even parse it (RecursionError), so the path is passed",
    )
    doc(
        "deep_100000_objects_unknown_key.json", s_text[:-1] + ',"zzz":' + '{"a":' * deep + "1" + "}" * deep + "}", contains=["64"]
    )
    doc(
        "deep_100000_particle.json",
        e_text.replace('"particles":10', '"particle":{"radius":' + "[" * deep + "]" * deep + '},"particles":10'),
        run=["erode"],
        python="erode",
        python_arg="text",
        contains=["64"],
    )
    doc("deep_100000_unclosed.json", "[" * deep, contains=["64"], note="unclosed as well as too deep: either limit")
    doc(
        "deep_65_unknown_key.json",
        s_text[:-1] + ',"zzz":' + "[" * 64 + "]" * 64 + "}",
        contains_any=["64", "zzz"],
        note="65 levels (the root object and 64 arrays): refused for depth or as an unknown key",
    )
    doc(
        "deep_65_particle.json",
        e_text.replace('"particles":10', '"particle":{"radius":' + "[" * 62 + "]" * 62 + '},"particles":10'),
        run=["erode"],
        python="erode",
        python_arg="text",
        contains_any=["64", "erosion.particle.radius"],
    )
    add(
        "document/huge_65mib.json",
        None,
        run=["island"],
        exit=2,
        python="load_scene",
        python_arg="path",
        path=None,
        contains_any=["MiB", "67108864", "bytes"],
        generated="huge_65mib",
        note="65 MiB (a long string under an unknown key): refused by size, generated at test time",
    )
    add(
        "document/ring_100001_points.json",
        None,
        run=["island"],
        exit=2,
        python="generate_island",
        path="island.rings[4].points",
        value="100001",
        generated="ring_100001_points",
        note="at most 100000 points per stroke; generated at test time",
    )
    add(
        "document/wind_100001_points.json",
        None,
        run=["island"],
        exit=2,
        python="generate_island",
        path="island.wind[0].points",
        value="100001",
        generated="wind_100001_points",
    )
    add(
        "document/profile_100001_points.json",
        None,
        run=["island"],
        exit=2,
        python="generate_island",
        path="island.profile.points",
        value="100001",
        generated="profile_100001_points",
    )
    add(
        "document/flow_stroke_100001_points.json",
        None,
        run=["erode"],
        exit=2,
        python="erode",
        path="erosion.flow.air.strokes[0].points",
        value="100001",
        generated="flow_stroke_100001_points",
    )
    add(
        "document/emitter_stroke_100001_points.json",
        None,
        run=["erode"],
        exit=2,
        python="erode",
        path="erosion.emitter.points",
        value="100001",
        generated="emitter_stroke_100001_points",
    )


def generated_document(name, S=None):
    """The bytes of a generated case (too big to commit)."""
    if S is None:
        S = default_scene()
    if name == "huge_65mib":
        text = json.dumps(S, separators=(",", ":"))
        pad = 65 * 1024 * 1024 - len(text)
        return (text[:-1] + ',"zzz":"' + "x" * pad + '"}').encode()
    n = 100001
    if name == "ring_100001_points":
        pts = [[round(2000 * math.cos(2 * math.pi * i / n), 1), round(1800 * math.sin(2 * math.pi * i / n), 1)] for i in range(n)]
        return json.dumps(set_at(S, "island.rings[4].points", pts), separators=(",", ":")).encode()
    if name == "wind_100001_points":
        pts = [[-1700 + 0.034 * i, -1100 + 0.01 * i] for i in range(n)]
        return json.dumps(set_at(S, "island.wind[0].points", pts), separators=(",", ":")).encode()
    if name == "profile_100001_points":
        pts = [[0.027 * i, 310 - 0.011 * i] for i in range(n)]
        return json.dumps(set_at(S, "island.profile.points", pts), separators=(",", ":")).encode()
    if name == "flow_stroke_100001_points":
        pts = [[0.0048 * i, 240, 50] for i in range(n)]
        d = set_at(erosion_base(), "erosion.flow.air", {"kind": "strokes", "strokes": [{"points": pts, "width": 50, "speed": 2}]})
        return json.dumps(d, separators=(",", ":")).encode()
    if name == "emitter_stroke_100001_points":
        pts = [[0.0048 * i, 240, 100] for i in range(n)]
        d = set_at(erosion_base(), "erosion.emitter", {"kind": "stroke", "points": pts})
        return json.dumps(d, separators=(",", ":")).encode()
    raise KeyError(name)


# ---------------------------------------------------------------------------------------------
# broken files: PLY terrains, VDB flows, scene paths, outputs


def ply(
    vertices, faces, per_face=3, header_extra="", vertex_count=None, face_count=None, body_cut=None, fmt="binary_little_endian"
):
    vc = len(vertices) if vertex_count is None else vertex_count
    fc = len(faces) if face_count is None else face_count
    head = (
        f"ply\nformat {fmt} 1.0\n{header_extra}element vertex {vc}\nproperty float x\nproperty float y\nproperty float z\n"
        f"element face {fc}\nproperty list uchar uint vertex_indices\nend_header\n"
    ).encode()
    body = b"".join(struct.pack("<fff", *v) for v in vertices)
    for f in faces:
        body += struct.pack("<B", len(f)) + struct.pack(f"<{len(f)}I", *f)
    if body_cut is not None:
        body = body[:body_cut]
    return head + body


def sheet(n=4, size=10.0, z=lambda x, y: 0.0):
    """An open grid sheet facing up: (n+1)^2 vertices, 2 n^2 triangles."""
    vs = [(i * size / n, j * size / n, z(i, j)) for j in range(n + 1) for i in range(n + 1)]
    fs = []
    for j in range(n):
        for i in range(n):
            a, b, c, d = j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i + 1, (j + 1) * (n + 1) + i
            fs += [(a, b, c), (a, c, d)]
    return vs, fs


def file_cases(S):
    def mesh_case(name, data, path="erosion.terrain.mesh", exit=None, note=None, **kw):
        ply_file = f"files/{name}.ply"
        FILES[ply_file] = data
        doc = set_at(erosion_base(), "erosion.terrain", {"representation": "mesh", "mesh": f"{name}.ply"})
        extra = {"note": note} if note else {}
        extra.update(kw)
        add(
            f"files/{name}.json",
            doc,
            run=["erode"],
            path=path,
            value=f"{name}.ply",
            exit=exit,
            python="erode",
            rewrite=["erosion.terrain.mesh"],
            **extra,
        )

    vs, fs = sheet()
    mesh_case("ply_empty", b"")
    mesh_case("ply_text", b"this is not a mesh\n")
    mesh_case("ply_header_only", ply(vs, fs)[: ply(vs, fs).index(b"end_header\n") + 11])
    mesh_case("ply_no_end_header", ply(vs, fs).replace(b"end_header\n", b""))
    mesh_case("ply_truncated_vertices", ply(vs, fs, body_cut=30))
    mesh_case("ply_truncated_faces", ply(vs, fs, body_cut=len(vs) * 12 + 20))
    mesh_case(
        "ply_vertex_count_4e9", ply(vs, fs, vertex_count=4000000000), note="the header's count must not be trusted for allocation"
    )
    mesh_case("ply_face_count_4e9", ply(vs, fs, face_count=4000000000))
    mesh_case(
        "ply_face_count_2_pow_22_plus_1", ply(vs, fs, face_count=2**22 + 1), note="more than 2^22 triangles (and truncated)"
    )
    mesh_case("ply_vertex_count_negative", ply(vs, fs, vertex_count=-1))
    mesh_case("ply_vertex_count_word", ply(vs, fs).replace(b"element vertex 25", b"element vertex many"))
    mesh_case("ply_ascii", ply(vs, fs, fmt="ascii"))
    mesh_case("ply_big_endian", ply(vs, fs, fmt="binary_big_endian"))
    mesh_case("ply_quads", ply(vs, [(0, 1, 6, 5), (1, 2, 7, 6)]))
    mesh_case("ply_mixed_faces", ply(vs, [(0, 1, 6), (1, 2, 7, 6)]))
    mesh_case("ply_face_255_indices", ply(vs, [tuple(range(25)) * 10 + (0, 1, 2, 3, 4)]))
    mesh_case("ply_index_out_of_range", ply(vs, fs + [(0, 1, 99)]))
    mesh_case("ply_index_huge", ply(vs, fs + [(0, 1, 0xFFFFFFFF)]))
    mesh_case("ply_nan_vertex", ply([(float("nan"), 0, 0)] + vs[1:], fs))
    mesh_case("ply_inf_vertex", ply(vs[:-1] + [(0, float("inf"), 0)], fs))
    mesh_case(
        "ply_huge_coordinates",
        ply([(x * 1e30, y * 1e30, z) for x, y, z in vs], fs),
        note="vertices at 1e31 m: beyond the world's extent (1e7 m)",
    )
    mesh_case("ply_no_faces", ply(vs, []))
    mesh_case("ply_no_vertices", ply([], []))
    mesh_case(
        "ply_degenerate",
        ply([(x, 0.0, 0.0) for x, y, z in vs], fs),
        note="a sheet squashed onto a line: consistent triangles, every one of zero area",
    )
    mesh_case("ply_faces_down", ply(vs, [(a, c, b) for a, b, c in fs]), note="an open sheet facing down")
    tet_v = [(0, 0, 0), (10, 0, 0), (0, 10, 0), (0, 0, 10)]
    mesh_case(
        "ply_inside_out", ply(tet_v, [(0, 1, 2), (0, 3, 1), (0, 2, 3), (1, 3, 2)]), note="a closed tetrahedron, normals inwards"
    )
    mesh_case("ply_non_manifold", ply(tet_v + [(5, 5, -10)], [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3), (0, 1, 4), (0, 1, 2)]))
    mesh_case("ply_unknown_element", ply(vs, fs, header_extra="element edge 3\nproperty int vertex1\n"))
    d = set_at(erosion_base(), "erosion.terrain", {"representation": "mesh", "mesh": "."})
    add(
        "files/ply_is_directory.json",
        d,
        run=["erode"],
        path="erosion.terrain.mesh",
        exit=1,
        python="erode",
        rewrite=["erosion.terrain.mesh"],
        note="the mesh path names a folder (the case folder)",
    )

    # VDB flows: a density-only VDB (a small island's ground) and broken ones
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(CLI)), "python"))
    import atoll

    small = set_at(S, "island.grid.resolution", [16, 16])
    os.makedirs(os.path.join(HERE, "files"), exist_ok=True)
    tmp = os.path.join(HERE, "files", "_tmp.vdb")
    atoll.write_height_vdb(atoll.generate_island(small), tmp)
    with open(tmp, "rb") as f:
        density_vdb = f.read()
    os.remove(tmp)

    def vdb_case(name, data, grid=None, path="erosion.flow.water.path", value=None, exit=None, note=None):
        vdb_file = f"files/{name}.vdb"
        FILES[vdb_file] = data
        flow = {"kind": "vdb", "path": f"{name}.vdb"}
        if grid:
            flow["grid"] = grid
        doc = set_at(erosion_base("underwater"), "erosion.flow.water", flow)
        extra = {"note": note} if note else {}
        add(
            f"files/{name}.json",
            doc,
            run=["erode"],
            path=path,
            value=value or f"{name}.vdb",
            exit=exit,
            python="erode",
            rewrite=["erosion.flow.water.path"],
            **extra,
        )

    vdb_case("vdb_empty", b"")
    vdb_case("vdb_text", b"not a vdb file\n")
    vdb_case("vdb_garbage", bytes((i * 97 + 13) % 256 for i in range(4096)))
    vdb_case("vdb_truncated", density_vdb[: len(density_vdb) // 2], path=["erosion.flow.water.path", "erosion.flow.water.grid"])
    vdb_case("vdb_header_only", density_vdb[:64])
    vdb_case(
        "vdb_no_vel_grid",
        density_vdb,
        path=["erosion.flow.water.grid", "erosion.flow.water.path"],
        value="vel",
        note="the file holds only a float grid 'density'; the default grid 'vel' is missing",
    )
    vdb_case(
        "vdb_float_grid",
        density_vdb,
        grid="density",
        path="erosion.flow.water.grid",
        value="density",
        note="a float grid is not a vector grid",
    )
    vdb_case("vdb_grid_empty_name", density_vdb, grid="", path="erosion.flow.water.grid")
    d = set_at(erosion_base("underwater"), "erosion.flow.water", {"kind": "vdb", "path": "."})
    add(
        "files/vdb_is_directory.json",
        d,
        run=["erode"],
        path="erosion.flow.water.path",
        exit=1,
        python="erode",
        rewrite=["erosion.flow.water.path"],
    )

    # scene files that are not there
    for run in (["island"], ["validate"], ["erode"]):
        add(
            f"files/missing_scene_{run[0]}.json",
            None,
            run=run,
            path=None,
            value="missing_scene_" + run[0] + ".json",
            exit=1,
            python="load_scene" if run[0] != "erode" else None,
            python_arg="path",
            no_file=True,
        )
    for run in (["island"], ["validate"], ["erode"]):
        add(
            f"files/scene_is_dir_{run[0]}",
            None,
            run=run,
            path=None,
            value="scene_is_dir_" + run[0],
            exit=1,
            python="load_scene" if run[0] != "erode" else None,
            python_arg="path",
            scene_is_dir=True,
            note="a folder given as the scene: a file error, not 'is not valid JSON'",
        )

    # outputs that cannot be written: the target exists as a folder
    island_outputs = ("island.exr", "island.png", "island.ply", "island.scene.json")
    for target in island_outputs:
        add(
            f"files/out_{target.replace('.', '_')}_is_dir.json",
            S,
            run=["island"],
            path=target,
            exit=1,
            python=None,
            out_dirs=[target],
            note="nothing is written: the folder stays as it was",
        )
    for preset, targets in (("rain", ("rain.exr", "rain.ply", "rain.erosion.json")), ("coastal", ("coastal.vdb", "coastal.ply"))):
        for target in targets:
            add(
                f"files/out_{target.replace('.', '_')}_is_dir.json",
                erosion_base(preset),
                run=["erode"],
                path=target,
                exit=1,
                python=None,
                out_dirs=[target],
            )
    add(
        "files/out_is_file_island.json",
        S,
        run=["island"],
        path="sentinel.txt",
        exit=1,
        python=None,
        out_is_file=True,
        note="-o names an existing file",
    )
    add("files/out_is_file_erode.json", erosion_base(), run=["erode"], path="sentinel.txt", exit=1, python=None, out_is_file=True)


def cli_cases(S):
    FILES["cli/scene.json"] = json.dumps(S, separators=(",", ":")).encode()
    FILES["cli/erosion.json"] = json.dumps(erosion_base(), separators=(",", ":")).encode()

    def cli(name, run, scene, args, contains_any, value=None, note=None):
        extra = {"note": note} if note else {}
        add(
            f"cli/{name}",
            None,
            run=run,
            args=args,
            path=None,
            contains_any=contains_any,
            value=value,
            exit=None,
            python=None,
            scene=scene,
            **extra,
        )

    for name, v in (
        ("0", "0"),
        ("negative", "-5"),
        ("1", "1"),
        ("8193", "8193"),
        ("100000", "100000"),
        ("word", "abc"),
        ("fraction", "64.5"),
        ("empty", ""),
    ):
        cli(f"island_resolution_{name}", ["island"], "cli/scene.json", ["-r", v], ["resolution"], v or None)
    for name, flag, v in (
        ("particles_negative", "--particles", "-5"),
        ("particles_2e6", "--particles", "2000000"),
        ("particles_word", "--particles", "many"),
        ("iterations_negative", "--iterations", "-1"),
        ("iterations_20000", "--iterations", "20000"),
    ):
        cli(f"erode_{name}", ["erode"], "cli/erosion.json", [flag, v], [flag[2:]], v)
    cli(
        "erode_preset_empty",
        ["erode"],
        "cli/erosion.json",
        ["-p", ""],
        ["preset"],
        note="an empty preset name is not 'no preset'",
    )
    cli("erode_preset_unknown", ["erode"], "cli/erosion.json", ["-p", "nosuchpreset"], ["preset"], "nosuchpreset")
    cli(
        "erode_particles_times_iterations",
        ["erode"],
        "cli/erosion.json",
        ["--particles", "1000000", "--iterations", "11"],
        ["particles", "iterations"],
        note="1.1e7 > 1e7 particles in all",
    )
    for name, v in (("0", "0"), ("negative", "-1"), ("2000", "2000"), ("word", "all")):
        cli(f"threads_{name}_island", ["-j", v, "island"], "cli/scene.json", [], ["threads"], v)
    cli("threads_0_erode", ["-j", "0", "erode"], "cli/erosion.json", [], ["threads"], "0")
    cli("unknown_flag", ["island"], "cli/scene.json", ["--frobnicate"], ["frobnicate"])


def main():
    S = default_scene()
    island_cases(S)
    validate_cases(S)
    erosion_cases(S)
    document_cases(S)
    file_cases(S)
    cli_cases(S)
    for folder in ("island", "validate", "erosion", "document", "files", "cli"):
        shutil.rmtree(os.path.join(HERE, folder), ignore_errors=True)
    for rel, data in FILES.items():
        path = os.path.join(HERE, rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "wb") as f:
            f.write(data)
    with open(os.path.join(HERE, "cases.json"), "w") as f:
        f.write("[\n" + ",\n".join(json.dumps(c) for c in CASES) + "\n]\n")
    counts = {}
    for c in CASES:
        counts[c["file"].split("/")[0]] = counts.get(c["file"].split("/")[0], 0) + 1
    print(f"{len(CASES)} cases: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    # the bases must be valid: a case is bad for its one change only
    for rel in ("cli/scene.json", "cli/erosion.json"):
        run = subprocess.run(
            [CLI, "validate" if "scene" in rel else "erode", os.path.join(HERE, rel)]
            + ([] if "scene" in rel else ["-o", os.path.join(HERE, "_check")]),
            capture_output=True,
            text=True,
        )
        shutil.rmtree(os.path.join(HERE, "_check"), ignore_errors=True)
        print(rel, "base valid" if run.returncode == 0 else "BASE INVALID: " + run.stderr)


if __name__ == "__main__":
    main()
