#pragma once
/// @file HeightFieldMesh.h
/// @brief Triangle and quad connectivity of a height field.
#include <cstdint>
#include <vector>

#include "atoll/core/Grid.h"

namespace Atoll::mesh {

/// @brief An indexed triangle mesh.
struct TriangleMesh {
  std::vector<float> positions;     ///< x, y, z per vertex [m]
  std::vector<uint32_t> triangles;  ///< three vertex indices per triangle
};

/// @brief Meshes a height field: vertex j*nx+i at (geometry().position(i, j), height(i, j)) [m],
/// two triangles per cell, counter-clockwise seen from +Z (so normals point up).
/// A 1-sample-wide grid gives vertices and no triangles.
/// @throws InputError if the grid is empty, has a non-finite height or cell size, a zero cell
///         size, or more vertices than 32-bit indices can address.
TriangleMesh heightFieldMesh(const Grid<float>& height);

/// @brief A closed solid under a height field: the surface of heightFieldMesh (vertices 0 ..
/// nx*ny - 1), the same grid at z = bottom facing down (vertices nx*ny ..), and walls along the
/// four borders facing out. Every edge is shared by two triangles in opposite directions.
/// @throws InputError as heightFieldMesh, or if the grid has fewer than 2 x 2 samples, or
///         bottom is not finite or not below every sample.
TriangleMesh heightFieldSolid(const Grid<float>& height, double bottom);

/// @brief Quad connectivity of an nx*ny height field: 4 indices per cell, (i,j), (i+1,j),
/// (i+1,j+1), (i,j+1) with vertex index j*nx+i, counter-clockwise seen from +Z for positive
/// cell sizes; cells in row-major order.
/// @throws InputError if nx or ny is not positive or the vertex count exceeds 32-bit indices.
std::vector<uint32_t> heightFieldQuads(int nx, int ny);

}  // namespace Atoll::mesh
