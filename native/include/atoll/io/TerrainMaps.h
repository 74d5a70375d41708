#pragma once
/// @file TerrainMaps.h
/// @brief A terrain and its data maps as the files height-field tools read: a float EXR
/// heightmap (Gaea, World Machine), 16-bit PNG heightmap and masks, and one multi-channel EXR
/// whose channels are named like Houdini's height-field layers (docs/maps.md).
#include <cstdint>
#include <map>
#include <string>

#include "atoll/core/Grid.h"

namespace Atoll::io {

/// @brief D8 flow accumulation [cells]: every sample gives its water (one cell of area plus all
/// it received) to the one of its 8 neighbours with the steepest descent, the drop [m] divided by
/// the distance to it [m] (the cell size along X or Y, the diagonal of a cell for the corners).
/// A sample with no strictly lower neighbour inside the grid (a pit, a flat, an edge sloping
/// outwards) keeps its water. The result is the number of samples that drain through each
/// sample, itself included (>= 1). Samples are visited from the highest to the lowest (ties in
/// index order) and equal slopes go to the first neighbour in a fixed order, so the result is
/// deterministic; O(n log n). Counts above 2^24 are rounded to the nearest float.
/// @throws InputError if the grid is empty, a height is not finite or the cell size is not
///         positive and finite.
Grid<float> flowAccumulation(const Grid<float>& height);

/// @brief What writeTerrainMaps writes: `height` is required, the others are optional (null).
/// Every grid has the height's size; the height's geometry places them all.
struct TerrainMapsInput {
  const Grid<float>* height = nullptr;          ///< terrain height [m], finite
  const Grid<std::uint8_t>* regions = nullptr;  ///< region ids (island::Region), one mask per id present
  const Grid<float>* erosion = nullptr;         ///< thickness removed per sample [m], >= 0
  const Grid<float>* deposition = nullptr;      ///< thickness laid down per sample [m], >= 0
};

/// @brief Writes the maps of a terrain into `dir` (created if needed) as <stem>.<map>.<ext>,
/// atomically (StagedFiles: all of them or none):
/// - `height.exr` (one FLOAT channel `Y` [m]) and `height.png` (16-bit grey, min..max height
///   over 0..65535, the range in tEXt chunks `atoll:height_min` / `atoll:height_max` [m]);
/// - `mask_<region>.png` for each region present (65535 inside, 0 outside);
/// - `erosion.png` and `sediment.png` (deposition) when given (0..max over 0..65535), and with
///   either of them `change.png` (deposition - erosion, a missing one taken as zero: 32768 = no
///   change, +max|change| at 65535, -max|change| at 1);
/// - `flow.png`: D8 flow accumulation, log-scaled: log(acc) / log(max acc) over 0..65535;
/// - `layers.exr`: FLOAT channels height [m], mask_<region> (0/1), erosion, sediment, change [m]
///   and flow [cells], those available;
/// - `maps.json`: the files, channels, units, each PNG's mapping to physical values, the grid.
/// Images are top views, north up, as writeExr's: row 0 is grid row ny-1, column x is grid i.
/// @return the written paths by map name: height_exr, height_png, mask_<region>, erosion,
///         sediment, change, flow, layers, json.
/// @throws InputError naming the grid if the height is missing or empty, a grid differs from
///         the height in size, a height is not finite, an erosion or deposition value is negative
///         or not finite, a region id is unknown, or the stem is not a plain file name.
/// @throws IoError naming the path if a file cannot be written.
std::map<std::string, std::string> writeTerrainMaps(const TerrainMapsInput& maps, const std::string& dir,
                                                    const std::string& stem);

}  // namespace Atoll::io
