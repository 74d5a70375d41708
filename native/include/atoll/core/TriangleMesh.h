#pragma once
/// @file TriangleMesh.h
/// @brief An indexed triangle mesh, and the connectivity of a height-field grid: the plain
/// surface data every layer exchanges (terrains ray-trace it, the mesh layer builds it, io writes it).
#include <cstdint>
#include <vector>

#include "atoll/core/Grid.h"

namespace Atoll {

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

/// @brief Quad connectivity of an nx*ny height field: 4 indices per cell, (i,j), (i+1,j),
/// (i+1,j+1), (i,j+1) with vertex index j*nx+i, counter-clockwise seen from +Z for positive
/// cell sizes; cells in row-major order.
/// @throws InputError if nx or ny is not positive or the vertex count exceeds 32-bit indices.
std::vector<uint32_t> heightFieldQuads(int nx, int ny);

}  // namespace Atoll
