#pragma once
/// @file HeightFieldMesh.h
/// @brief Meshes of height fields (the surface and its connectivity live in core/TriangleMesh.h).
#include "atoll/core/Grid.h"
#include "atoll/core/TriangleMesh.h"

namespace Atoll::mesh {

using Atoll::heightFieldMesh;
using Atoll::heightFieldQuads;
using Atoll::TriangleMesh;

/// @brief A closed solid under a height field: the surface of heightFieldMesh (vertices 0 ..
/// nx*ny - 1), the same grid at z = bottom facing down (vertices nx*ny ..), and walls along the
/// four borders facing out. Every edge is shared by two triangles in opposite directions.
/// @throws InputError as heightFieldMesh, or if the grid has fewer than 2 x 2 samples, or
///         bottom is not finite or not below every sample.
TriangleMesh heightFieldSolid(const Grid<float>& height, double bottom);

}  // namespace Atoll::mesh
