/// @file HeightFieldMesh.cpp
/// @brief Triangle and quad meshes of height fields.
#include "atoll/mesh/HeightFieldMesh.h"

#include <cmath>
#include <utility>
#include <vector>
#include <limits>
#include <string>

#include "atoll/core/Error.h"

namespace Atoll::mesh {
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

TriangleMesh heightFieldSolid(const Grid<float>& height, double bottom) {
  TriangleMesh mesh = heightFieldMesh(height);
  const GridGeometry& g = height.geometry();
  if (g.nx < 2 || g.ny < 2) throw InputError("height", "a solid needs at least 2 x 2 samples");
  for (float h : height.values())
    if (!(bottom < h)) throw InputError("bottom", "must lie below every sample, got " + valueText(bottom));
  const uint32_t n = static_cast<uint32_t>(g.count());
  if (uint64_t(n) * 2 > std::numeric_limits<uint32_t>::max()) throw InputError("height", "too many samples for a solid");
  const std::size_t top = mesh.triangles.size();
  mesh.positions.resize(2 * mesh.positions.size());
  for (uint32_t v = 0; v < n; ++v) {
    mesh.positions[3 * (n + v)] = mesh.positions[3 * v];
    mesh.positions[3 * (n + v) + 1] = mesh.positions[3 * v + 1];
    mesh.positions[3 * (n + v) + 2] = static_cast<float>(bottom);
  }
  for (std::size_t t = 0; t < top; t += 3)  // the floor: the surface's triangles reversed
    mesh.triangles.insert(mesh.triangles.end(), {n + mesh.triangles[t], n + mesh.triangles[t + 2], n + mesh.triangles[t + 1]});
  // The border, walked counter-clockwise seen from the side the surface faces; outside is on
  // the right of each edge p -> q.
  std::vector<uint32_t> loop;
  const uint32_t w = static_cast<uint32_t>(g.nx), hgt = static_cast<uint32_t>(g.ny);
  for (uint32_t i = 0; i + 1 < w; ++i) loop.push_back(i);
  for (uint32_t j = 0; j + 1 < hgt; ++j) loop.push_back(j * w + w - 1);
  for (uint32_t i = w - 1; i > 0; --i) loop.push_back((hgt - 1) * w + i);
  for (uint32_t j = hgt - 1; j > 0; --j) loop.push_back(j * w);
  const bool mirrored = (g.cellSize.x < 0) != (g.cellSize.y < 0);
  for (std::size_t e = 0; e < loop.size(); ++e) {
    uint32_t p = loop[e], q = loop[(e + 1) % loop.size()];
    if (mirrored) std::swap(p, q);
    mesh.triangles.insert(mesh.triangles.end(), {p, n + p, n + q, p, n + q, q});
  }
  return mesh;
}

}  // namespace Atoll::mesh
