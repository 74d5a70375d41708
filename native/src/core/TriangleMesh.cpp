/// @file TriangleMesh.cpp
/// @brief Triangle and quad connectivity of height fields.
#include "atoll/core/TriangleMesh.h"

#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "atoll/core/Error.h"

namespace Atoll {
namespace {

void checkVertexCount(int nx, int ny, const std::string& field) {
  if (nx <= 0 || ny <= 0) {
    throw InputError(field, "grid is empty (" + std::to_string(nx) + " x " + std::to_string(ny) + ")");
  }
  const uint64_t count = static_cast<uint64_t>(nx) * static_cast<uint64_t>(ny);
  if (count > std::numeric_limits<uint32_t>::max()) {
    throw InputError(field, std::to_string(nx) + " x " + std::to_string(ny) + " vertices exceed 32-bit indices");
  }
}

}  // namespace

std::vector<uint32_t> heightFieldQuads(int nx, int ny) {
  checkVertexCount(nx, ny, "nx, ny");
  std::vector<uint32_t> quads;
  quads.reserve(static_cast<std::size_t>(nx - 1) * static_cast<std::size_t>(ny - 1) * 4);
  const uint32_t w = static_cast<uint32_t>(nx);
  for (uint32_t j = 0; j + 1 < static_cast<uint32_t>(ny); ++j) {
    for (uint32_t i = 0; i + 1 < w; ++i) {
      const uint32_t a = j * w + i;
      quads.insert(quads.end(), {a, a + 1, a + 1 + w, a + w});
    }
  }
  return quads;
}

TriangleMesh heightFieldMesh(const Grid<float>& height) {
  const GridGeometry& g = height.geometry();
  checkVertexCount(g.nx, g.ny, "height");
  if (height.size() != g.count()) throw InputError("height", "grid holds fewer values than nx * ny");
  if (!std::isfinite(g.cellSize.x) || !std::isfinite(g.cellSize.y) || g.cellSize.x == 0 || g.cellSize.y == 0 ||
      !isFinite(g.origin)) {
    throw InputError("height.geometry", "origin and cell size must be finite and cell sizes non-zero, got cell (" +
                                            std::to_string(g.cellSize.x) + ", " + std::to_string(g.cellSize.y) + ")");
  }
  TriangleMesh mesh;
  mesh.positions.resize(g.count() * 3);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const float h = height(i, j);
      if (!std::isfinite(h)) {
        throw InputError("height", "height at (" + std::to_string(i) + ", " + std::to_string(j) + ") is not finite");
      }
      const Vec2 p = g.position(i, j);
      float* out = mesh.positions.data() + (static_cast<std::size_t>(j) * g.nx + i) * 3;
      out[0] = static_cast<float>(p.x);
      out[1] = static_cast<float>(p.y);
      out[2] = h;
    }
  }
  // A mirrored grid (one negative cell size) reverses the winding; swap to stay CCW from +Z.
  const bool mirrored = (g.cellSize.x < 0) != (g.cellSize.y < 0);
  const std::vector<uint32_t> quads = heightFieldQuads(g.nx, g.ny);
  mesh.triangles.reserve(quads.size() / 4 * 6);
  for (std::size_t q = 0; q < quads.size(); q += 4) {
    const uint32_t a = quads[q], b = quads[q + 1], c = quads[q + 2], d = quads[q + 3];
    if (!mirrored) {
      mesh.triangles.insert(mesh.triangles.end(), {a, b, c, a, c, d});
    } else {
      mesh.triangles.insert(mesh.triangles.end(), {a, c, b, a, d, c});
    }
  }
  return mesh;
}

}  // namespace Atoll
