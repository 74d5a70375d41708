"""atoll.sample_mesh_heights (Embree, in the engine) against the add-on's former sampling: a Python
loop casting one ray straight down per sample through Blender's BVHTree (run under bpy in a child
process, as that loop was), and against a brute-force reference (every triangle under every sample,
in double precision); then the validation of its arguments."""

import os
import subprocess
import sys

import numpy as np
import pytest

import atoll

# The loop the add-on ran before (erosion_build.raycast_heights), for a mesh given in world space.
OLD_LOOP = r"""
import sys
import bpy  # noqa: F401  (mathutils comes with bpy)
import numpy as np
from mathutils import Vector
from mathutils.bvhtree import BVHTree

d = np.load(sys.argv[1])
vertices, triangles, origin, cell = d["vertices"], d["triangles"], d["origin"], d["cell_size"]
ny, nx = (int(s) for s in d["shape"])
bvh = BVHTree.FromPolygons(vertices.tolist(), triangles.tolist())
lo, hi = vertices.min(axis=0), vertices.max(axis=0)
top = float(hi[2]) + max(1.0, 0.01 * float(hi[2] - lo[2]))
heights = np.full((ny, nx), np.nan)
for j in range(ny):
    for i in range(nx):
        location = bvh.ray_cast(Vector((origin[0] + cell[0] * i, origin[1] + cell[1] * j, top)),
                                Vector((0.0, 0.0, -1.0)))[0]
        if location is not None:
            heights[j, i] = location.z
np.save(sys.argv[2], heights)
sys.stdout.flush()
import os
os._exit(0)
"""


def grid_triangles(n):
    k = np.arange(n * n).reshape(n, n)
    lower = np.stack([k[:-1, :-1].ravel(), k[:-1, 1:].ravel(), k[1:, 1:].ravel()], axis=1)
    upper = np.stack([k[:-1, :-1].ravel(), k[1:, 1:].ravel(), k[1:, :-1].ravel()], axis=1)
    return np.concatenate([lower, upper])


def bumpy_sheet(n=12, offset=(0.0, 0.0, 0.0), seed=1):
    """An irregular open sheet: a jittered grid of n x n vertices over a wavy surface."""
    rng = np.random.default_rng(seed)
    xs, ys = np.meshgrid(np.linspace(-50.0, 50.0, n), np.linspace(-30.0, 40.0, n))
    xs = xs + rng.uniform(-2.0, 2.0, xs.shape)
    ys = ys + rng.uniform(-2.0, 2.0, ys.shape)
    z = 5.0 * np.sin(xs / 13.0) + 3.0 * np.cos(ys / 7.0) + rng.uniform(-0.5, 0.5, xs.shape)
    return np.column_stack([xs.ravel(), ys.ravel(), z.ravel()]) + offset, grid_triangles(n)


def with_roof(vertices, triangles):
    """The sheet and, 20 m above its middle, a tilted square roof (an overhang)."""
    roof = np.array([[-20.0, -10.0, 30.0], [15.0, -10.0, 32.0], [15.0, 20.0, 35.0], [-20.0, 20.0, 33.0]])
    n = len(vertices)
    faces = np.array([[n, n + 1, n + 2], [n, n + 2, n + 3]])
    return np.concatenate([vertices, roof]), np.concatenate([triangles, faces])


def brute_force(vertices, triangles, origin, cell, shape):
    """Highest point of any triangle over each sample (barycentric test in XY), NaN where none."""
    ny, nx = shape
    px = origin[0] + cell[0] * np.arange(nx)
    py = origin[1] + cell[1] * np.arange(ny)
    gx, gy = np.meshgrid(px, py)
    best = np.full(shape, -np.inf)
    for a, b, c in vertices[triangles]:
        d = (b[1] - c[1]) * (a[0] - c[0]) + (c[0] - b[0]) * (a[1] - c[1])
        if abs(d) < 1e-12:
            continue
        u = ((b[1] - c[1]) * (gx - c[0]) + (c[0] - b[0]) * (gy - c[1])) / d
        v = ((c[1] - a[1]) * (gx - c[0]) + (a[0] - c[0]) * (gy - c[1])) / d
        w = 1.0 - u - v
        inside = (u >= 0) & (v >= 0) & (w >= 0)
        best = np.where(inside, np.maximum(best, u * a[2] + v * b[2] + w * c[2]), best)
    return np.where(np.isfinite(best), best, np.nan)


def old_loop(tmp_path, vertices, triangles, origin, cell, shape):
    spec, out = tmp_path / "mesh.npz", tmp_path / "heights.npy"
    np.savez(spec, vertices=vertices, triangles=triangles, origin=origin, cell_size=cell, shape=shape)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    run = subprocess.run(
        [sys.executable, "-c", OLD_LOOP, str(spec), str(out)], capture_output=True, text=True, env=env, timeout=300
    )
    assert run.returncode == 0, run.stderr[-3000:]
    return np.load(out)


# A grid in general position over the mesh and beyond it: no sample on an edge or a vertex.
ORIGIN, CELL, SHAPE = (-56.3, -35.1), (1.37, 1.11), (72, 86)


@pytest.mark.parametrize("roof", [False, True], ids=["sheet", "overhang"])
def test_same_heights_as_the_old_ray_cast_loop(tmp_path, roof):
    vertices, triangles = bumpy_sheet()
    if roof:
        vertices, triangles = with_roof(vertices, triangles)
    old = old_loop(tmp_path, vertices, triangles, ORIGIN, CELL, SHAPE)
    new = atoll.sample_mesh_heights(vertices, triangles, ORIGIN, CELL, SHAPE)
    assert new.dtype == np.float32 and new.shape == SHAPE
    np.testing.assert_array_equal(np.isnan(new), np.isnan(old))  # the same samples miss the mesh
    assert 0 < np.isnan(new).sum() < new.size
    hit = ~np.isnan(old)
    np.testing.assert_allclose(new[hit], old[hit], rtol=0, atol=2e-5)  # the old loop worked in float32
    if roof:
        assert (new > 29.0).sum() > 100, "the overhang's roof is the highest surface where it is"


def test_heights_are_the_highest_surface_in_double_precision():
    vertices, triangles = with_roof(*bumpy_sheet(n=9, seed=4))
    vertices = vertices.astype(np.float32).astype(np.float64)  # what the engine sees
    reference = brute_force(vertices, triangles, ORIGIN, CELL, SHAPE)
    new = atoll.sample_mesh_heights(vertices, triangles, ORIGIN, CELL, SHAPE)
    np.testing.assert_array_equal(np.isnan(new), np.isnan(reference))
    hit = ~np.isnan(reference)
    np.testing.assert_allclose(new[hit], reference[hit], rtol=0, atol=1e-5)


def test_far_from_the_origin_the_heights_are_as_precise():
    """Rays are traced about the mesh's centre and heights come from the hit triangle's plane in
    double precision: 1000 km out, where float32 coordinates are 6 cm apart, the heights are still
    those of the (float32) mesh to a tenth of a millimetre."""
    offset = np.array([1e6, -1e6, 250.0])
    vertices, triangles = bumpy_sheet()
    away = (vertices + offset).astype(np.float32).astype(np.float64)  # what the engine sees
    origin = np.add(ORIGIN, offset[:2])
    new = atoll.sample_mesh_heights(away, triangles, origin, CELL, SHAPE)
    reference = brute_force(away, triangles, origin, CELL, SHAPE)
    np.testing.assert_array_equal(np.isnan(new), np.isnan(reference))
    hit = ~np.isnan(reference)
    np.testing.assert_allclose(new[hit], reference[hit], rtol=0, atol=1e-4)


def test_missing_value_and_a_closed_mesh():
    # an octahedron: the top half is what a ray from above meets
    vertices = np.array([[10, 0, 0], [0, 10, 0], [-10, 0, 0], [0, -10, 0], [0, 0, 10], [0, 0, -10]], dtype=float)
    triangles = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4], [1, 0, 5], [2, 1, 5], [3, 2, 5], [0, 3, 5]])
    h = atoll.sample_mesh_heights(vertices, triangles, (-12.05, -12.05), (0.5, 0.5), (49, 49), missing=-99.0)
    x = -12.05 + 0.5 * np.arange(49)
    gx, gy = np.meshgrid(x, x)
    expected = 10.0 - np.abs(gx) - np.abs(gy)
    inside, outside = expected > 1e-6, expected < -1e-6  # (a few samples lie on the outline)
    np.testing.assert_allclose(h[inside], expected[inside], atol=1e-5)
    assert (h[outside] == -99.0).all() and outside.sum() > 1000


def test_sample_mesh_fills_what_misses_with_the_lowest_height():
    vertices, triangles = bumpy_sheet()
    grid = atoll.mesh_grid.sample_mesh(vertices, triangles, resolution=64)
    assert grid.kind == "SAMPLED" and max(grid.shape) == 64 and np.isfinite(grid.height).all()
    raw = atoll.sample_mesh_heights(vertices, triangles, grid.origin, grid.cell_size, grid.shape)
    missed = np.isnan(raw)
    assert missed.any()
    assert (grid.height[missed] == np.float32(vertices[:, 2].min())).all()
    np.testing.assert_array_equal(grid.height[~missed], raw[~missed])


BAD = [
    ({"vertices": [[0.0, 0.0, np.nan], [1, 0, 0], [0, 1, 0]]}, r"^vertices: vertex 0 is not finite"),
    ({"vertices": np.zeros((0, 3))}, r"^vertices: the mesh has no vertices"),
    ({"vertices": np.zeros((3, 2))}, r"^vertices: must be an \(n, 3\) array"),
    ({"vertices": [[0, 0, 0], [1, 0, 0], [0, 2e7, 0]]}, r"^vertices: vertex 2 lies beyond"),
    ({"triangles": np.zeros((0, 3), dtype=int)}, r"^triangles: the mesh has no triangles"),
    ({"triangles": [[0, 1, 3]]}, r"^triangles: index 3 is not a vertex"),
    ({"triangles": [[0, 1, -1]]}, r"^triangles: index -1 is not a vertex"),
    ({"triangles": [[0.0, 1.0, 2.0]]}, r"^triangles: must hold vertex indices"),
    ({"origin": (np.nan, 0.0)}, r"^origin\[0\]: must be finite"),
    ({"cell_size": (1.0, 0.0)}, r"^cell_size\[1\]: must be positive"),
    ({"cell_size": (-1.0, 1.0)}, r"^cell_size\[0\]: must be positive"),
    ({"shape": (0, 4)}, r"^shape: \(0, 4\) samples"),
    ({"shape": (4, atoll.LIMITS["grid_side"] + 1)}, r"^shape: .* 1 to 8192 per side"),
    ({"shape": 4}, r"^shape: must be two sample counts"),
]


@pytest.mark.parametrize("change, message", BAD, ids=[f"{next(iter(c))}-{i}" for i, (c, _) in enumerate(BAD)])
def test_bad_arguments_are_named(change, message):
    args = {
        "vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]],
        "triangles": [[0, 1, 2]],
        "origin": (0.0, 0.0),
        "cell_size": (0.5, 0.5),
        "shape": (3, 3),
    }
    args.update(change)
    with pytest.raises(atoll.SceneError, match=message):
        atoll.sample_mesh_heights(**args)


def test_the_engine_checks_what_reaches_it():
    """The native function refuses bad input itself (for callers that skip the wrapper)."""
    native = atoll._atoll
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32)
    triangle = np.array([[0, 1, 2]], dtype=np.uint32)
    broken = vertices.copy()
    broken[2, 2] = np.nan
    with pytest.raises(ValueError, match=r"^vertices: vertex 2"):
        native.sample_mesh_heights(broken, triangle, (0, 0), (1, 1), (2, 2), 0.0)
    with pytest.raises(ValueError, match=r"^triangles: triangle 0 uses vertex 7"):
        native.sample_mesh_heights(vertices, np.array([[0, 1, 7]], dtype=np.uint32), (0, 0), (1, 1), (2, 2), 0.0)
    with pytest.raises(ValueError, match=r"^shape: is 2 x 0"):
        native.sample_mesh_heights(vertices, triangle, (0, 0), (1, 1), (0, 2), 0.0)
    with pytest.raises(ValueError, match=r"^cell_size\[0\]"):
        native.sample_mesh_heights(vertices, triangle, (0, 0), (0, 1), (2, 2), 0.0)
