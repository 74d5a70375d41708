"""The shipped ecosystem scenes (presets/ecosystem/scenes/) show what the thesis' figures show:
each test measures the behaviour from the returned objects and fields against a control run
that lacks the cause (the mutual exclusion, the arch, the beaches, the falling sea)."""

import copy
import json
import math
import os

import numpy as np

import atoll

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCENES = os.path.join(ROOT, "presets", "ecosystem", "scenes")


def load(name):
    with open(os.path.join(SCENES, f"{name}.json")) as f:
        return json.load(f)


def of_type(result, *types):
    return [o for o in result.objects if o["type"] in types]


def grid_value(result, field, point):
    """The field's value at the grid sample nearest to a point [m]."""
    i = round((point[0] - result.origin[0]) / result.cell_size[0])
    j = round((point[1] - result.origin[1]) / result.cell_size[1])
    ny, nx = field.shape[:2]
    return field[min(max(j, 0), ny - 1), min(max(i, 0), nx - 1)]


def segment_distance(p, a, b):
    p, a, b = (np.asarray(v, dtype=float) for v in (p, a, b))
    t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * (b - a))))


def polyline_distance(p, points, closed):
    pts = list(points) + ([points[0]] if closed else [])
    return min(segment_distance(p, a, b) for a, b in zip(pts, pts[1:], strict=False))


def inside_polygon(p, polygon):
    """Even-odd rule: is the point inside the closed outline?"""
    x, y = p
    inside = False
    for (x0, y0), (x1, y1) in zip(polygon, list(polygon[1:]) + list(polygon[:1]), strict=True):
        if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
            inside = not inside
    return inside


# --- Fig. 3.8: three coral colonies share an annulus -------------------------------------------


def colony_layout(result):
    """Around the annulus: how often the colony type changes from one object to the next (sorted
    by angle), and the smallest distance between two objects of different types [m]."""
    objects = of_type(result, "colony_a", "colony_b", "colony_c")
    types = np.array([o["type"] for o in objects])
    xy = np.array([o["points"][0] for o in objects])
    sequence = types[np.argsort(np.arctan2(xy[:, 1], xy[:, 0]))]
    changes = int(np.sum(sequence != np.roll(sequence, 1)))
    gaps = [np.hypot(*(xy[types == t][:, None] - xy[types != t][None]).transpose(2, 0, 1)).min() for t in set(types)]
    return changes, float(min(gaps)), len(objects)


def without_exclusion(scene):
    """The colonies settle wherever their own larvae are, whatever the other types' larvae."""
    control = copy.deepcopy(scene)
    for t in control["ecosystem"]["definitions"]["types"].values():
        t["fitness"] = " * ".join(f for f in t["fitness"].split(" * ") if "0.000001)" not in f)
    return control


def test_colonies_hold_three_separate_sectors_of_the_annulus():
    scene = load("colonies")
    result = atoll.run_ecosystem(scene)
    changes, gap, count = colony_layout(result)
    # Three sectors: the type changes three times around the ring, and the borders stay open.
    assert count >= 90
    assert changes <= 6
    assert gap >= 4.0
    # Every colony lies in the annulus the fitness allows.
    for o in result.objects:
        assert 26.0 <= math.hypot(*o["points"][0]) <= 50.0
    control = atoll.run_ecosystem(without_exclusion(scene))
    control_changes, control_gap, _ = colony_layout(control)
    assert control_changes >= 30
    assert control_gap < 2.0


# --- Fig. 3.9: rocks, pebbles, sand and ripples below an arch in a canyon ---------------------


def test_rocks_gather_under_the_forced_arch_of_the_canyon():
    scene = load("canyon")
    result = atoll.run_ecosystem(scene)
    (arch,) = of_type(result, "arch")
    a, b = arch["points"][0], arch["points"][-1]
    rocks = of_type(result, "rock")
    assert len(rocks) >= 5
    rock_distance = np.mean([segment_distance(o["points"][0], a, b) for o in rocks])
    # The canyon floor: the samples within 5 m of the valley's bottom.
    floor = result.base_height <= result.base_height.min() + 5.0
    j, i = np.nonzero(floor)
    xs, ys = result.origin[0] + i * result.cell_size[0], result.origin[1] + j * result.cell_size[1]
    floor_distance = np.mean([segment_distance((x, y), a, b) for x, y in zip(xs, ys, strict=True)])
    assert rock_distance < 0.2 * floor_distance
    # The cascade goes on: pebbles near the rocks, sand, ripples on the sand.
    assert len(of_type(result, "pebble")) >= 10 and of_type(result, "ripple")
    assert result.materials["sand"].max() > 0.1
    control = copy.deepcopy(scene)
    control["ecosystem"]["objects"] = [o for o in control["ecosystem"]["objects"] if o["type"] != "arch"]
    control_result = atoll.run_ecosystem(control)
    assert not of_type(control_result, "rock", "pebble", "ripple")
    assert control_result.materials["rock_deposit"].max() == 0.0


# --- Fig. 3.10: the coral island ---------------------------------------------------------------


def depth_at(result, point):
    return result.water_level - float(grid_value(result, result.height, point))


def test_the_coral_island_has_trees_by_its_beaches_and_algae_on_its_lagoon_sand():
    scene = load("coral_island")
    result = atoll.run_ecosystem(scene)
    beaches = of_type(result, "beach")
    trees = of_type(result, "tree")
    algae = of_type(result, "algae")
    lagoons = of_type(result, "lagoon_sand")
    corals = of_type(result, "coral_polyp", "coral_colony")
    assert beaches and len(trees) >= 5 and algae and lagoons and of_type(result, "reef")
    # Trees on land, by a beach.
    assert np.mean([depth_at(result, o["points"][0]) for o in trees]) < 0.0
    beach_distance = [
        0.0 if inside_polygon(t["points"][0], b["points"]) else polyline_distance(t["points"][0], b["points"], True)
        for t in trees
        for b in beaches
    ]
    nearest = np.array(beach_distance).reshape(len(trees), len(beaches)).min(axis=1)
    assert nearest.mean() < 200.0
    # Algae on the lagoon's sand: most inside a lagoon_sand region, every one on sand (a region
    # refits after its algae were judged, so an alga may lie just off its final outline).
    in_lagoon = [any(inside_polygon(o["points"][0], lagoon["points"]) for lagoon in lagoons) for o in algae]
    assert sum(in_lagoon) >= 0.5 * len(algae)
    assert min(grid_value(result, result.materials["sand"], o["points"][0]) for o in algae) > 0.01
    # Corals under water (on the terrain before the objects' heights), in their depth band.
    coral_depths = np.array([result.water_level - float(grid_value(result, result.base_height, o["points"][0])) for o in corals])
    assert len(corals) >= 20 and np.all(coral_depths > 0.0) and np.all(coral_depths < 8.0)
    # Without beaches no tree grows.
    control = copy.deepcopy(scene)
    control["ecosystem"]["definitions"]["types"]["beach"]["fitness"] = "0"
    control_result = atoll.run_ecosystem(control)
    assert not of_type(control_result, "beach", "tree")


# --- Fig. 3.5: the sea falls, the corals follow it down -----------------------------------------


def coral_depths_below_the_original_level(result, level):
    return np.array([level - float(grid_value(result, result.base_height, o["points"][0])) for o in of_type(result, "coral")])


def test_corals_die_when_the_sea_falls_and_new_ones_grow_lower():
    scene = load("falling_sea")
    level = scene["ecosystem"]["water_level"]
    result = atoll.run_ecosystem(scene)
    control = copy.deepcopy(scene)
    control["ecosystem"]["events"] = []
    control_result = atoll.run_ecosystem(control)
    fallen = coral_depths_below_the_original_level(result, level)
    steady = coral_depths_below_the_original_level(control_result, level)
    assert len(fallen) >= 20 and len(steady) >= 20
    # The living corals sit about as much deeper (w.r.t. the original level) as the sea fell.
    assert fallen.mean() - steady.mean() > 4.0
    assert sum(r["died"] for r in result.reports) >= 20
    assert sum(r["died"] for r in control_result.reports) == 0
