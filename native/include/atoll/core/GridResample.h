#pragma once
/// @file GridResample.h
/// @brief A height grid resampled on another spacing over the same extent (a terrain's
/// `terrain.cell_size` / `terrain.cells` applied to heights another section or the caller gives).
#include <string>

#include "atoll/core/Grid.h"

namespace Atoll {

/// @brief `grid` resampled bilinearly on square cells of `cell` [m] over the same XY extent:
/// sample (0, 0) stays at the grid's origin; the last row and column may stop short of the old
/// extent's far side by less than a cell. At least 2 x 2 samples.
/// @throws InputError(field) for a cell that is not a positive finite length or that makes a
/// grid larger than limits::kMaxGridSide per side or limits::kMaxGridSamples in all.
Grid<float> resampleGrid(const Grid<float>& grid, double cell, const std::string& field);

/// @brief The square cell [m] that puts nx x ny samples over an (x, y) extent [m]: the larger of
/// the two spacings, so that neither count is exceeded.
/// @throws InputError(field) unless nx, ny >= 2.
double cellForSamples(int nx, int ny, Vec2 extent, const std::string& field);

}  // namespace Atoll
