"""The island through the Python API: arrays, determinism, files and error messages."""

import copy
import json
import math
import struct

import numpy as np
import pytest

import atoll


def small_scene(resolution=96):
    scene = atoll.default_scene()
    scene["island"]["grid"]["resolution"] = [resolution, resolution]
    return scene


def test_default_scene_generates_every_region():
    island = atoll.generate_island(small_scene())
    assert island.height.shape == (96, 96) and island.height.dtype == np.float32
    assert island.regions.dtype == np.uint8 and island.coral.dtype == np.float32
    assert set(np.unique(island.regions)) == set(range(len(atoll.REGIONS)))
    assert np.isfinite(island.height).all()
    assert (island.coral >= 0).all()
    assert atoll.REGIONS[0] == "island" and atoll.REGIONS[-1] == "abyss"


def test_non_square_grid_and_placement():
    scene = small_scene()
    scene["island"]["grid"] = {"resolution": [80, 40], "size": [4000, 2000], "center": [100, -50]}
    island = atoll.generate_island(scene)
    assert island.height.shape == (40, 80)
    assert island.cell_size == pytest.approx((50.0, 50.0))
    assert island.origin == pytest.approx((100 - 2000 + 25, -50 - 1000 + 25))


def test_dict_and_json_text_give_the_same_arrays_and_are_deterministic():
    scene = small_scene()
    a = atoll.generate_island(scene)
    b = atoll.generate_island(json.dumps(scene))
    c = atoll.generate_island(scene)
    for name in ("height", "regions", "coral", "xtilde"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
        assert np.array_equal(getattr(a, name), getattr(c, name))


def test_subsidence_lowers_the_island_but_corals_keep_up():
    scene = small_scene(128)
    scene["island"]["subsidence"] = 0.0
    young = atoll.generate_island(scene)
    scene["island"]["subsidence"] = 0.8
    old = atoll.generate_island(scene)
    land = young.regions == atoll.REGION_IDS["island"]
    assert old.height[land].max() < 0.5 * young.height[land].max()
    crest = old.regions == atoll.REGION_IDS["reef_crest"]
    depth = scene["island"]["coral"]["crest_depth"]
    assert abs(float(np.median(old.height[crest])) + depth) < 1.0


def test_heightfield_mesh_matches_the_grid():
    island = atoll.generate_island(small_scene(32))
    vertices, quads = atoll.heightfield_mesh(island)
    assert vertices.shape == (32 * 32, 3) and quads.shape == (31 * 31, 4)
    xs, ys = island.positions()
    assert np.allclose(vertices[:, 0], xs.ravel()) and np.allclose(vertices[:, 2], island.height.ravel())
    # counter-clockwise seen from above: positive signed area of each quad's first triangle
    a, b, c = (vertices[quads[:, k], :2] for k in range(3))
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    assert (area > 0).all()


def test_write_outputs(tmp_path):
    island = atoll.generate_island(small_scene(48))
    paths = atoll.write_outputs(island, tmp_path / "out", "demo")
    with open(paths["png"], "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    assert struct.unpack(">II", head[16:24]) == (48, 48)
    with open(paths["exr"], "rb") as f:
        assert f.read(4) == b"\x76\x2f\x31\x01"  # OpenEXR magic
    with open(paths["ply"], "rb") as f:
        header = f.read(512).split(b"end_header")[0].decode()
    assert "element vertex 2304" in header and "element face 2209" in header
    for name in ("height", "coral", "xtilde", "region"):
        assert f" {name}" in header


def test_scene_file_round_trip(tmp_path):
    scene = small_scene()
    atoll.save_scene(scene, tmp_path / "s.json")
    loaded = atoll.load_scene(tmp_path / "s.json")
    assert loaded == atoll.normalize_scene(scene)
    assert np.array_equal(atoll.generate_island(loaded).height, atoll.generate_island(scene).height)


def error_of(scene):
    with pytest.raises(atoll.SceneError) as err:
        atoll.generate_island(scene)
    assert isinstance(err.value, ValueError)
    return str(err.value)


def test_errors_name_the_field():
    scene = small_scene()
    bad = copy.deepcopy(scene)
    bad["island"]["rings"][1]["points"] = bad["island"]["rings"][1]["points"][:20]
    bad["island"]["rings"][1]["closed"] = False
    assert "island.rings[1] ('beach'): ring is open" in error_of(bad)

    bad = copy.deepcopy(scene)
    bad["island"]["rings"][2]["points"][5][0] = math.nan
    assert error_of(bad).startswith("island.rings[2].points[5][0]: must be a finite number")

    bad = copy.deepcopy(scene)
    bad["island"]["subsidence"] = 2
    assert error_of(bad).startswith("island.subsidence: must be in [0, 1]")

    bad = copy.deepcopy(scene)
    bad["island"]["grid"]["resolution"] = [10**6, 10**6]
    assert error_of(bad).startswith("island.grid.resolution")

    bad = copy.deepcopy(scene)
    bad["island"]["subsidance"] = 0.1
    assert "island.subsidance: unknown key" in error_of(bad)

    bad = copy.deepcopy(scene)
    bad["island"]["profile"]["points"] = [[0, 10], [500, 0], [100, -5], [900, -50]]
    assert "island.profile.points[2]: goes backwards at point 2" in error_of(bad)

    bad = copy.deepcopy(scene)
    bad["island"]["center"] = [9000, 9000]
    assert "is not inside this ring" in error_of(bad)

    assert "scene: is not valid JSON" in error_of("{oops")


def test_load_scene_errors(tmp_path):
    with pytest.raises(OSError, match="cannot read scene file"):
        atoll.load_scene(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text('{"island": {"rings": 3}}')
    with pytest.raises(atoll.SceneError, match="island.rings"):
        atoll.load_scene(tmp_path / "bad.json")


def test_cancelled_job():
    job = atoll.Job()
    job.cancel()
    with pytest.raises(atoll.Cancelled):
        atoll.generate_island(small_scene(), job)


def test_the_island_is_the_engine_s_own_type_its_arrays_views_and_it_pickles():
    import pickle

    scene = atoll.default_scene()
    scene["island"]["grid"]["resolution"] = [40, 40]
    island = atoll.generate_island(scene)
    assert type(island) is atoll.Island and island.height.base is not None  # a view of the island, no copy
    again = pickle.loads(pickle.dumps(island))
    for name in ("height", "regions", "coral", "xtilde"):
        np.testing.assert_array_equal(getattr(again, name), getattr(island, name))
        assert getattr(again, name).dtype == getattr(island, name).dtype
    assert (again.origin, again.cell_size, again.water_level, again.center) == (
        island.origin,
        island.cell_size,
        island.water_level,
        island.center,
    )
    rebuilt = atoll.Island(
        island.height, island.regions, island.coral, island.xtilde, island.origin, island.cell_size, 0.0, island.center
    )
    np.testing.assert_array_equal(rebuilt.height, island.height)
    with pytest.raises(ValueError, match="regions/coral/xtilde"):
        atoll.Island(
            island.height, island.regions[:-1], island.coral, island.xtilde, island.origin, island.cell_size, 0.0, (0, 0)
        )
