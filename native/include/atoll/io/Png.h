#pragma once
/// @file Png.h
/// @brief 8-bit RGB PNG previews of terrains and 16-bit greyscale PNG maps.
#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "atoll/core/Grid.h"

namespace Atoll::io {

/// @brief Writes an 8-bit RGB PNG file; rgb holds width*height*3 bytes, row 0 = top of image.
/// @throws InputError if width/height are not positive or rgb has the wrong size.
/// @throws IoError if the file cannot be written (message names the path and the reason).
void writePng(const std::string& path, int width, int height, const std::vector<uint8_t>& rgb);

/// @brief Writes a 16-bit greyscale PNG file; gray holds width*height samples, row 0 = top of
/// image (stored big-endian, as PNG requires). Each (keyword, text) pair becomes an uncompressed
/// tEXt chunk before the image data.
/// @throws InputError if width/height are not positive, gray has the wrong size, or a keyword is
///         not 1..79 printable Latin-1 characters (PNG's rule) or a text holds a NUL.
/// @throws IoError if the file cannot be written (message names the path and the reason).
void writePng16(const std::string& path, int width, int height, const std::vector<std::uint16_t>& gray,
                const std::vector<std::pair<std::string, std::string>>& text = {});

/// @brief Top-view shaded-relief preview of a terrain: nx*ny*3 RGB bytes, row 0 = north
/// (grid row j = ny-1), column x = grid column i.
/// Each pixel takes the colour of its region id (regionColours[id]), multiplied by a hillshade
/// (sun from the north-west at 45 deg elevation, slopes from central differences of `height`
/// [m] over the grid's real cell size [m]; flat ground has shade 1), then, below
/// `waterLevel` [m], blended towards sea blue and darkened with depth. Pure, deterministic,
/// parallel over rows.
/// @throws InputError if the grids are empty or differ in size, a height or the water level is
///         not finite, the cell size is not positive, or a region id has no colour.
std::vector<uint8_t> shadedRelief(const Grid<float>& height, const Grid<uint8_t>& regions,
                                  const std::vector<std::array<uint8_t, 3>>& regionColours, double waterLevel);

}  // namespace Atoll::io
