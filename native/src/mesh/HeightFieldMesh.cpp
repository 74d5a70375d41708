/// @file HeightFieldMesh.cpp
/// @brief The closed solid under a height field.
#include "atoll/mesh/HeightFieldMesh.h"

#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "atoll/core/Error.h"

namespace Atoll::mesh {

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
