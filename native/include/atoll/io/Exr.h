#pragma once
/// @file Exr.h
/// @brief Multi-channel OpenEXR images of terrain grids (top view, north up).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "atoll/core/Grid.h"

namespace Atoll::io {

/// @brief One channel to write: a name and exactly one of a float grid or a uint32 grid.
/// Float grids are stored as 32-bit FLOAT, uint grids as 32-bit UINT. The grids are borrowed,
/// not owned, and must outlive the writeExr call.
struct ExrChannel {
  std::string name;                       ///< EXR channel name (non-empty, unique in the file)
  const Grid<float>* floats = nullptr;    ///< values in the caller's units (e.g. metres)
  const Grid<uint32_t>* uints = nullptr;  ///< integer labels/ids
};

/// @brief An EXR image read back: its channels as grids, by channel name.
struct ExrImage {
  /// @brief Size of the image and, when the file carries the `atoll:origin` and
  /// `atoll:cellSize` attributes, the world placement [m]; otherwise origin 0 and cell 1.
  GridGeometry geometry;
  std::map<std::string, Grid<float>> floats;    ///< FLOAT and HALF channels (as 32-bit floats)
  std::map<std::string, Grid<uint32_t>> uints;  ///< UINT channels
};

/// @brief Writes grids as one scanline, ZIP-compressed EXR file.
/// Image row 0 is the north edge (grid row j = ny-1) so the image reads as a top view; pixel
/// column x is grid column i. The grid origin and cell size [m] are stored in the V2d header
/// attributes `atoll:origin` and `atoll:cellSize`.
/// @throws InputError if there are no channels, a channel has no or two grids, an empty or
///         duplicate name, or the grids differ in size or placement.
/// @throws IoError if the file cannot be written (message names the path and the reason).
void writeExr(const std::string& path, const std::vector<ExrChannel>& channels);

/// @brief Reads an EXR file written by writeExr (or any flat scanline/tiled EXR) into grids,
/// undoing the north-up row order: grid (i, j) = pixel (x = i, row = ny-1-j).
/// @throws IoError if the file cannot be opened or decoded (message names the path).
ExrImage readExr(const std::string& path);

}  // namespace Atoll::io
