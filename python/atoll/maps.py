"""A terrain and its data maps as height-field tools read them (docs/maps.md): a float EXR
heightmap with one channel ``Y`` (Gaea, World Machine), a 16-bit PNG heightmap, one 16-bit mask
per region, erosion, sediment, net change and D8 flow maps, one EXR whose channels are named like
Houdini's height-field layers, and a JSON sidecar with every map's units and value range."""

import os
from numbers import Real

import numpy as np

from . import _atoll


def _pair(value, name):
    if isinstance(value, Real):
        return (float(value), float(value))
    try:
        x, y = value
    except (TypeError, ValueError):
        raise _atoll.InputError(f"{name}: must be a number or an (x, y) pair, got {value!r}") from None
    return (float(x), float(y))


def _regions(regions):
    """Region ids as uint8, refusing values a uint8 cast would wrap."""
    if regions is None:
        return None
    regions = np.asarray(regions)
    if regions.dtype.kind not in "iub":
        raise _atoll.InputError(f"regions: must be integer region ids (atoll.REGIONS), got dtype {regions.dtype}")
    if regions.size and (int(regions.min()) < 0 or int(regions.max()) > 255):
        raise _atoll.InputError(f"regions: ids must be 0..{len(_atoll.REGIONS) - 1} (atoll.REGIONS)")
    return np.ascontiguousarray(regions, dtype=np.uint8)


def write_maps(
    folder: str | os.PathLike,
    stem: str,
    height: np.ndarray,
    origin: tuple[float, float],
    cell_size: float | tuple[float, float],
    regions: np.ndarray | None = None,
    erosion: np.ndarray | None = None,
    deposition: np.ndarray | None = None,
) -> dict[str, str]:
    """Writes the maps of a terrain into ``folder`` as ``<stem>.<map>.<ext>``, all files or none.

    ``height`` is a (ny, nx) array [m], row j the world-Y index, column i the world-X index;
    ``origin`` the world (x, y) of sample [0, 0] and ``cell_size`` the spacing [m] (one number
    for square cells). ``regions`` (ids of atoll.REGIONS) adds one mask per region present;
    ``erosion`` and ``deposition`` (thickness removed / laid per sample, >= 0 [m]) add the
    erosion, sediment and net change maps. Returns the written paths by map name: height_exr,
    height_png, mask_<region>, erosion, sediment, change, flow, layers, json.
    Raises atoll's InputError (a ValueError) naming the bad array, OSError if a file cannot be
    written.
    """
    return _atoll.write_terrain_maps(
        os.fspath(folder),
        stem,
        height,
        _pair(origin, "origin"),
        _pair(cell_size, "cell_size"),
        _regions(regions),
        erosion,
        deposition,
    )


def write_island_maps(island: _atoll.Island, folder: str | os.PathLike, stem: str = "island") -> dict[str, str]:
    """The maps of a generated island: its heights and one mask per region (write_maps)."""
    return write_maps(folder, stem, island.height, island.origin, island.cell_size, regions=island.regions)


def write_erosion_maps(
    result: _atoll.ErosionResult,
    folder: str | os.PathLike,
    stem: str = "eroded",
    regions: np.ndarray | None = None,
) -> dict[str, str]:
    """The maps of a height-based erosion result: its final heights, erosion, sediment
    (deposition) and net change, and the masks of ``regions`` if given (those of the island that
    was eroded, say). Raises InputError for a result that is not a height field."""
    if not result.height_based:
        raise _atoll.InputError(
            f"result: maps need a height field, and this result is {result.representation!r} "
            "(use atoll.write_erosion_outputs for its files)"
        )
    return write_maps(
        folder,
        stem,
        result.height,
        result.origin,
        result.cell_size,
        regions=regions,
        erosion=result.erosion,
        deposition=result.deposition,
    )


def flow_accumulation(height: np.ndarray, cell_size: float | tuple[float, float] = 1.0) -> np.ndarray:
    """D8 flow accumulation of a (ny, nx) height grid [m] with cells of ``cell_size`` [m]:
    float32 (ny, nx), the number of samples that drain through each sample, itself included."""
    return _atoll.flow_accumulation(height, _pair(cell_size, "cell_size"))
