#pragma once
/// @file MeshHeights.h
/// @brief Any triangle mesh seen from above as a height field: the highest surface over each
/// sample of a grid, found with Embree ray queries.
#include <cstdint>
#include <vector>

#include "atoll/core/Grid.h"

namespace Atoll::terrain {

/// @brief The height [m] of the highest point of a triangle mesh (`positions`: x, y, z per
/// vertex [m]; `triangles`: three vertex indices per triangle) straight above or below each
/// sample of `grid`: what a ray cast straight down from above the whole mesh meets first (both
/// sides of every triangle count). Samples whose vertical line misses the mesh (outside its outline,
/// through a hole) take `missing` (NaN works as a marker).
///
/// Embree (loaded at run time, see EmbreeLibrary) finds the triangle each ray meets first; the
/// height is then that triangle's plane at the sample's (x, y), in double precision, so it does
/// not depend on where the mesh sits in the world. Rays are traced in coordinates relative to
/// the mesh's centre. The result depends only on the inputs, not on the number of threads.
/// @throws InputError naming the field: no triangle, a position that is not finite or lies
///         beyond limits::kWorldExtent, a triangle index out of range, more than
///         limits::kMaxMeshTriangles triangles, a grid of no sample or more than the grid
///         limits (limits::kMaxGridSide per side, limits::kMaxGridSamples in all), a non-finite
///         origin or a cell size that is not in (0, limits::kMaxLength].
/// @throws IoError if the Embree library cannot be loaded or Embree reports an error.
Grid<float> sampleMeshHeights(const std::vector<float>& positions, const std::vector<std::uint32_t>& triangles,
                              const GridGeometry& grid, float missing);

}  // namespace Atoll::terrain
