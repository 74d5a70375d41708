"""Terrain maps (docs/maps.md) of a generated island and of an erosion result, decoded with a
PNG reader written here (zlib, struct: the five PNG filters), not the engine's."""

import json
import os
import struct
import subprocess
import zlib

import numpy as np
import pytest

import atoll

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CLI = os.path.join(os.environ.get("ATOLL_BUILD_DIR", os.path.join(ROOT, "build")), "bin", "atoll")


def small_island(resolution=48):
    scene = atoll.default_scene()
    scene["island"]["grid"]["resolution"] = [resolution, resolution]
    return atoll.generate_island(scene)


def read_png16(path):
    """(samples (height, width) uint16 with row 0 the top of the image, tEXt chunks) of a 16-bit
    greyscale PNG; asserts the format."""
    with open(path, "rb") as f:
        data = f.read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    at, idat, text, header = 8, b"", {}, None
    while at < len(data):
        (length,) = struct.unpack(">I", data[at : at + 4])
        kind = data[at + 4 : at + 8]
        body = data[at + 8 : at + 8 + length]
        (crc,) = struct.unpack(">I", data[at + 8 + length : at + 12 + length])
        assert crc == zlib.crc32(kind + body) & 0xFFFFFFFF
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        elif kind == b"tEXt":
            key, value = body.split(b"\0", 1)
            text[key.decode("latin-1")] = value.decode("latin-1")
        at += 12 + length
        if kind == b"IEND":
            break
    width, height, depth, colour, compression, filtering, interlace = header
    assert (depth, colour, compression, filtering, interlace) == (16, 0, 0, 0, 0)
    raw = zlib.decompress(idat)
    stride, bpp = width * 2, 2
    assert len(raw) == height * (stride + 1)
    rows, previous = [], bytearray(stride)
    for y in range(height):
        kind = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1 : (y + 1) * (stride + 1)])
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b = previous[x]
            c = previous[x - bpp] if x >= bpp else 0
            if kind == 0:
                pred = 0
            elif kind == 1:
                pred = a
            elif kind == 2:
                pred = b
            elif kind == 3:
                pred = (a + b) // 2
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            else:
                raise AssertionError(f"filter type {kind}")
            line[x] = (line[x] + pred) & 0xFF
        rows.append(struct.unpack(f">{width}H", bytes(line)))
        previous = line
    return np.array(rows, dtype=np.uint16), text


def north_up(grid):
    """A (ny, nx) grid as the images hold it: row 0 = grid row ny-1."""
    return np.asarray(grid)[::-1]


def test_island_maps_decode_to_the_island(tmp_path):
    island = small_island()
    paths = atoll.write_island_maps(island, tmp_path, stem="isle")
    present = sorted({atoll.REGIONS[r] for r in np.unique(island.regions)})
    assert len(present) >= 5  # the default island has its every band even at 48²
    expected = {"height_exr", "height_png", "flow", "layers", "json"} | {f"mask_{r}" for r in present}
    assert set(paths) == expected
    assert sorted(os.listdir(tmp_path)) == sorted(os.path.basename(p) for p in paths.values())
    for p in paths.values():
        assert os.path.dirname(p) == str(tmp_path) and os.path.basename(p).startswith("isle.")

    height = np.asarray(island.height, dtype=np.float64)
    lo, hi = height.min(), height.max()
    assert hi > lo
    samples, text = read_png16(paths["height_png"])
    assert samples.shape == island.height.shape
    assert float(text["atoll:height_min"]) == pytest.approx(lo, abs=1e-4)
    assert float(text["atoll:height_max"]) == pytest.approx(hi, abs=1e-4)
    decoded = lo + north_up(samples).astype(np.float64) / 65535.0 * (hi - lo)
    assert np.abs(decoded - height).max() <= (hi - lo) / 65535.0
    assert samples.min() == 0 and samples.max() == 65535

    union = np.zeros(island.height.shape, dtype=int)
    for region in present:
        mask, _ = read_png16(paths[f"mask_{region}"])
        assert set(np.unique(mask)) <= {0, 65535}
        inside = north_up(mask) == 65535
        assert np.array_equal(inside, island.regions == atoll.REGION_IDS[region])
        union += inside
    assert (union == 1).all()

    sidecar = json.load(open(paths["json"]))
    grid = sidecar["grid"]
    assert (grid["nx"], grid["ny"]) == (island.height.shape[1], island.height.shape[0])
    assert grid["origin"] == pytest.approx(list(island.origin))
    assert grid["cell_size"] == pytest.approx(list(island.cell_size))
    assert sidecar["height"]["min"] == pytest.approx(lo) and sidecar["height"]["max"] == pytest.approx(hi)
    assert sidecar["files"]["height_png"]["range"] == pytest.approx([lo, hi])
    assert sidecar["files"]["height_exr"]["channels"] == {"Y": {"quantity": "height", "unit": "m"}}
    for name, entry in sidecar["files"].items():
        assert os.path.join(str(tmp_path), entry["file"]) == paths[name]
    layer_names = set(sidecar["files"]["layers"]["channels"])
    assert layer_names == {"height", "flow"} | {f"mask_{r}" for r in present}


def test_flow_map_is_the_log_of_the_d8_accumulation(tmp_path):
    island = small_island()
    paths = atoll.write_island_maps(island, tmp_path)
    acc = atoll.maps.flow_accumulation(island.height, island.cell_size)
    assert acc.shape == island.height.shape and acc.min() >= 1
    # conservation: every sample's water ends in exactly one sample without a lower neighbour
    h = np.pad(np.asarray(island.height, dtype=np.float64), 1, constant_values=np.inf)
    ny, nx = island.height.shape
    lower = np.zeros((ny, nx), dtype=bool)
    for dj in (-1, 0, 1):
        for di in (-1, 0, 1):
            if di or dj:
                lower |= h[1 + dj : 1 + dj + ny, 1 + di : 1 + di + nx] < h[1:-1, 1:-1]
    assert acc[~lower].sum() == island.height.size
    samples, _ = read_png16(paths["flow"])
    top = float(acc.max())
    assert json.load(open(paths["json"]))["files"]["flow"]["range"] == pytest.approx([1.0, top])
    decoded = top ** (north_up(samples).astype(np.float64) / 65535.0)
    assert np.allclose(decoded, acc, rtol=np.log(top) / 65535.0)


def read_exr(path):
    """{channel: (pixel type, (height, width) array, row 0 = top)} of a scanline EXR without or
    with ZIP / ZIPS compression, decoded with struct and zlib (the OpenEXR file layout)."""
    with open(path, "rb") as f:
        data = f.read()
    assert struct.unpack("<I", data[:4])[0] == 20000630
    at, channels, compression, window = 8, [], None, None
    while data[at] != 0:
        name_end = data.index(b"\0", at)
        name = data[at:name_end].decode()
        type_end = data.index(b"\0", name_end + 1)
        (size,) = struct.unpack("<i", data[type_end + 1 : type_end + 5])
        value = data[type_end + 5 : type_end + 5 + size]
        if name == "channels":
            k = 0
            while value[k] != 0:
                end = value.index(b"\0", k)
                (pixel_type,) = struct.unpack("<i", value[end + 1 : end + 5])
                channels.append((value[k:end].decode(), pixel_type))
                k = end + 17
        elif name == "compression":
            compression = value[0]
        elif name == "dataWindow":
            window = struct.unpack("<4i", value)
        at = type_end + 5 + size
    at += 1
    assert compression in (0, 2, 3), compression  # none, ZIPS, ZIP
    assert all(t in (1, 2) for _, t in channels)  # HALF would need 2 bytes a sample; written are FLOAT / UINT
    width, height = window[2] - window[0] + 1, window[3] - window[1] + 1
    lines_per_chunk = {0: 1, 2: 1, 3: 16}[compression]
    chunks = (height + lines_per_chunk - 1) // lines_per_chunk
    offsets = struct.unpack(f"<{chunks}Q", data[at : at + 8 * chunks])
    planes = {name: np.empty((height, width), dtype="<f4" if t == 2 else "<u4") for name, t in channels}
    for offset in offsets:
        y, size = struct.unpack("<ii", data[offset : offset + 8])
        block = data[offset + 8 : offset + 8 + size]
        lines = min(lines_per_chunk, window[3] + 1 - y)
        expected = lines * width * 4 * len(channels)
        if compression and size < expected:
            d = np.frombuffer(zlib.decompress(block), dtype=np.uint8).astype(np.int64)
            d[1:] -= 128
            t = (np.cumsum(d) & 0xFF).astype(np.uint8)
            half = (len(t) + 1) // 2
            raw = np.empty_like(t)
            raw[0::2], raw[1::2] = t[:half], t[half:]
            block = raw.tobytes()
        assert len(block) == expected
        k = 0
        for line in range(y - window[1], y - window[1] + lines):
            for name, _ in channels:
                planes[name][line] = np.frombuffer(block[k : k + width * 4], dtype=planes[name].dtype)
                k += width * 4
    return {name: (t, planes[name]) for name, t in channels}


def test_exr_heightmap_is_one_float_channel_y_holding_the_heights_exactly(tmp_path):
    island = small_island()
    paths = atoll.write_island_maps(island, tmp_path)
    exr = read_exr(paths["height_exr"])
    assert list(exr) == ["Y"] and exr["Y"][0] == 2  # 2 = FLOAT
    assert np.array_equal(north_up(exr["Y"][1]), island.height)
    layers = read_exr(paths["layers"])
    assert {name: t for name, (t, _) in layers.items()} == {
        "height": 2,
        "flow": 2,
        **{f"mask_{atoll.REGIONS[r]}": 2 for r in np.unique(island.regions)},
    }
    assert np.array_equal(north_up(layers["height"][1]), island.height)
    assert np.array_equal(north_up(layers["flow"][1]), atoll.maps.flow_accumulation(island.height, island.cell_size))
    lagoon = north_up(layers["mask_lagoon"][1])
    assert set(np.unique(lagoon)) == {0.0, 1.0}
    assert np.array_equal(lagoon == 1.0, island.regions == atoll.REGION_IDS["lagoon"])


def test_erosion_maps_of_a_height_field_run(tmp_path):
    island = small_island(40)
    scene = {"erosion": {"preset": "rain", "particles": 400, "iterations": 2}}
    result = atoll.erode(scene, island.height, island.origin, island.cell_size)
    assert result.height_based
    paths = atoll.maps.write_erosion_maps(result, tmp_path, regions=island.regions)
    assert {"erosion", "sediment", "change", "mask_lagoon"} <= set(paths)
    sidecar = json.load(open(paths["json"]))
    erosion = np.asarray(result.erosion, dtype=np.float64)
    deposition = np.asarray(result.deposition, dtype=np.float64)
    assert erosion.max() > 0 and deposition.max() > 0
    assert sidecar["files"]["erosion"]["range"] == pytest.approx([0.0, erosion.max()])
    assert sidecar["files"]["sediment"]["range"] == pytest.approx([0.0, deposition.max()])
    ero, _ = read_png16(paths["erosion"])
    sed, _ = read_png16(paths["sediment"])
    change, _ = read_png16(paths["change"])
    assert np.abs(north_up(ero) / 65535.0 * erosion.max() - erosion).max() <= erosion.max() / 65535.0
    assert np.abs(north_up(sed) / 65535.0 * deposition.max() - deposition).max() <= deposition.max() / 65535.0
    net = np.asarray(result.deposition, dtype=np.float32) - np.asarray(result.erosion, dtype=np.float32)
    top = float(np.abs(net).max())
    assert sidecar["files"]["change"]["range"] == pytest.approx([-top, top])
    assert sidecar["files"]["change"]["zero"] == 32768
    assert np.abs((north_up(change).astype(np.float64) - 32768) / 32767 * top - net).max() <= top / 32767
    # no change -> exactly the zero sample
    assert (north_up(change)[net == 0] == 32768).all()
    layers = read_exr(paths["layers"])
    assert set(layers) == {
        "height",
        "erosion",
        "sediment",
        "change",
        "flow",
        *(f"mask_{atoll.REGIONS[r]}" for r in np.unique(island.regions)),
    }
    assert np.array_equal(north_up(layers["erosion"][1]), result.erosion)
    assert np.array_equal(north_up(layers["sediment"][1]), result.deposition)
    assert np.array_equal(north_up(layers["change"][1]), net)
    assert np.array_equal(north_up(read_exr(paths["height_exr"])["Y"][1]), result.height)


def test_the_cli_writes_the_maps_beside_the_island(tmp_path):
    run = subprocess.run([CLI, "island", "--maps", "-r", "48", "-o", str(tmp_path)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    names = set(os.listdir(tmp_path))
    assert {"island.exr", "island.png", "island.ply", "island.scene.json"} <= names
    assert {"island.height.exr", "island.height.png", "island.flow.png", "island.layers.exr", "island.maps.json"} <= names
    assert "island.mask_lagoon.png" in names
    for name in names - {"island.exr", "island.png", "island.ply", "island.scene.json"}:
        assert str(tmp_path / name) in run.stdout, name
    # the same maps as the API's, byte for byte
    island = small_island(48)
    api = atoll.write_island_maps(island, tmp_path / "api")
    for key, path in api.items():
        if key != "json":
            assert open(path, "rb").read() == open(tmp_path / os.path.basename(path), "rb").read(), key


def test_the_cli_erode_maps_and_refuses_a_volume(tmp_path):
    scene = tmp_path / "s.json"
    scene.write_text(json.dumps({"erosion": {"preset": "rain", "particles": 200, "iterations": 1}}))
    run = subprocess.run([CLI, "erode", str(scene), "--maps", "-o", str(tmp_path / "a")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert {"rain.erosion.png", "rain.sediment.png", "rain.change.png", "rain.height.exr"} <= set(os.listdir(tmp_path / "a"))
    scene.write_text(json.dumps({"erosion": {"preset": "coastal", "particles": 10, "iterations": 1}}))
    run = subprocess.run([CLI, "erode", str(scene), "--maps", "-o", str(tmp_path / "b")], capture_output=True, text=True)
    assert run.returncode != 0 and "height field" in run.stderr
    assert not (tmp_path / "b").exists()


def test_bad_inputs_name_the_problem(tmp_path):
    h = np.zeros((8, 10), dtype=np.float32)
    nan = h.copy()
    nan[3, 4] = np.nan
    with pytest.raises(ValueError, match=r"height.*\(4, 3\).*not finite"):
        atoll.write_maps(tmp_path, "t", nan, (0, 0), 1.0)
    with pytest.raises(ValueError, match=r"regions.*10 x 7.*10 x 8"):
        atoll.write_maps(tmp_path, "t", h, (0, 0), 1.0, regions=np.zeros((7, 10), dtype=np.uint8))
    with pytest.raises(ValueError, match=r"erosion.*negative"):
        atoll.write_maps(tmp_path, "t", h, (0, 0), 1.0, erosion=-np.ones_like(h))
    with pytest.raises(ValueError, match=r"regions.*id 9"):
        atoll.write_maps(tmp_path, "t", h, (0, 0), 1.0, regions=np.full(h.shape, 9, dtype=np.uint8))
    with pytest.raises(ValueError, match=r"regions"):
        atoll.write_maps(tmp_path, "t", h, (0, 0), 1.0, regions=np.full(h.shape, 300))
    with pytest.raises(ValueError, match=r"cell_size"):
        atoll.write_maps(tmp_path, "t", h, (0, 0), -1.0)
    with pytest.raises(ValueError, match=r"stem"):
        atoll.write_maps(tmp_path, "a/b", h, (0, 0), 1.0)
    assert os.listdir(tmp_path) == []
    with pytest.raises(OSError, match="/proc/atoll_maps"):
        atoll.write_maps("/proc/atoll_maps", "t", h, (0, 0), 1.0)
