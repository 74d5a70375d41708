/// @file MeshHeights.cpp
/// @brief Triangle meshes sampled from above into height fields by Embree ray queries.
#include "atoll/terrain/MeshHeights.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "EmbreeScene.h"
#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"
#include "atoll/core/Vec3.h"

namespace Atoll::terrain {
namespace {

void validate(const std::vector<float>& pos, const std::vector<std::uint32_t>& triangles, const GridGeometry& grid) {
  if (pos.empty() || pos.size() % 3 != 0)
    throw InputError("vertices", "needs x, y, z per vertex, got " + std::to_string(pos.size()) + " numbers");
  if (triangles.empty() || triangles.size() % 3 != 0)
    throw InputError("triangles",
                     "needs at least one triangle of 3 vertex indices, got " + std::to_string(triangles.size()) + " indices");
  const std::size_t nv = pos.size() / 3, nt = triangles.size() / 3;
  if (double(nt) > limits::kMaxMeshTriangles)
    throw InputError("triangles", std::to_string(nt) + " triangles; at most " +
                                      std::to_string(static_cast<long long>(limits::kMaxMeshTriangles)));
  if (nv >= std::numeric_limits<std::uint32_t>::max()) throw InputError("vertices", "too many vertices for 32-bit indices");
  for (std::size_t v = 0; v < nv; ++v) {
    for (int a = 0; a < 3; ++a) {
      const double c = pos[3 * v + a];
      if (!(std::abs(c) <= limits::kWorldExtent))
        throw InputError("vertices", "vertex " + std::to_string(v) + " has coordinate " + valueText(c) +
                                         " (must be finite, within " + valueText(limits::kWorldExtent) + " m)");
    }
  }
  for (std::size_t k = 0; k < triangles.size(); ++k)
    if (triangles[k] >= nv)
      throw InputError("triangles", "triangle " + std::to_string(k / 3) + " uses vertex " + std::to_string(triangles[k]) +
                                        " of " + std::to_string(nv));
  if (grid.nx < 1 || grid.ny < 1 || grid.nx > limits::kMaxGridSide || grid.ny > limits::kMaxGridSide ||
      double(grid.nx) * grid.ny > limits::kMaxGridSamples)
    throw InputError("shape", "is " + std::to_string(grid.nx) + " x " + std::to_string(grid.ny) + " samples; 1 to " +
                                  std::to_string(limits::kMaxGridSide) + " per side");
  limits::requirePoint(grid.origin, "origin");
  limits::requireLength(grid.cellSize.x, "cell_size[0]");
  limits::requireLength(grid.cellSize.y, "cell_size[1]");
}

Vec3 vertex(const std::vector<float>& positions, std::uint32_t v) {
  const float* p = &positions[3 * std::size_t(v)];
  return Vec3(p[0], p[1], p[2]);
}

}  // namespace

Grid<float> sampleMeshHeights(const std::vector<float>& positions, const std::vector<std::uint32_t>& triangles,
                              const GridGeometry& grid, float missing) {
  validate(positions, triangles, grid);
  const std::size_t nv = positions.size() / 3;
  Box3 box{Vec3(std::numeric_limits<double>::infinity()), Vec3(-std::numeric_limits<double>::infinity())};
  for (std::size_t v = 0; v < nv; ++v) {
    const Vec3 p = vertex(positions, static_cast<std::uint32_t>(v));
    box.min = glm::min(box.min, p);
    box.max = glm::max(box.max, p);
  }
  // Rays are traced relative to the mesh's centre, so that float precision does not depend on
  // where the mesh sits in the world; heights come from the hit triangle's plane in double.
  const Vec3 centre = 0.5 * (box.min + box.max);
  std::vector<float> local(positions.size());
  for (std::size_t v = 0; v < nv; ++v)
    for (int a = 0; a < 3; ++a) local[3 * v + a] = static_cast<float>(double(positions[3 * v + a]) - centre[a]);
  const detail::EmbreeScene scene(local.data(), nv, triangles.data(), triangles.size() / 3, false);

  const Vec3 extent = box.max - box.min;
  const double top = box.max.z - centre.z + std::max(1.0, 0.01 * extent.z);  // above everything
  const double margin = 1e-6 * std::max({extent.x, extent.y, extent.z, 1.0});
  Grid<float> heights(grid, missing);
  const float down[3] = {0.0f, 0.0f, -1.0f};
  tbb::parallel_for(tbb::blocked_range<int>(0, grid.ny), [&](const tbb::blocked_range<int>& rows) {
    for (int j = rows.begin(); j != rows.end(); ++j) {
      for (int i = 0; i < grid.nx; ++i) {
        const Vec2 p = grid.position(i, j);
        if (p.x < box.min.x - margin || p.x > box.max.x + margin || p.y < box.min.y - margin || p.y > box.max.y + margin)
          continue;  // beyond the mesh's outline: no ray can hit
        const float org[3] = {static_cast<float>(p.x - centre.x), static_cast<float>(p.y - centre.y), static_cast<float>(top)};
        const auto hit = scene.firstHit(org, down, 0.0f, std::numeric_limits<float>::infinity());
        if (!hit) continue;
        const std::uint32_t* tri = &triangles[3 * std::size_t(hit->triangle)];
        const Vec3 a = vertex(positions, tri[0]), b = vertex(positions, tri[1]), c = vertex(positions, tri[2]);
        const Vec3 n = glm::cross(b - a, c - a);
        double z;
        if (std::abs(n.z) > 1e-9 * glm::length(n)) {
          z = a.z - (n.x * (p.x - a.x) + n.y * (p.y - a.y)) / n.z;  // the triangle's plane over (x, y)
        } else {
          z = centre.z + top - double(hit->t);  // a vertical triangle met at its edge
        }
        heights(i, j) = static_cast<float>(z);
      }
    }
  });
  return heights;
}

}  // namespace Atoll::terrain
