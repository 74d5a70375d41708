/// @file SkyExposure.cpp
/// @brief Sky exposure of height fields by Embree occlusion rays.
#include "atoll/terrain/SkyExposure.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "EmbreeScene.h"
#include "atoll/core/Error.h"
#include "atoll/core/TriangleMesh.h"

namespace Atoll::terrain {
namespace {

constexpr int kMaxRays = 4096;
constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr double kGoldenFraction = 0.61803398874989484820458683436564;  // 1/phi

uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// Uniform double in [0, 1) from the top 53 bits.
double unit(uint64_t h) { return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0); }

struct Dir {
  double x, y, z;
};

/// Cosine-weighted hemisphere set: a Vogel (sunflower) spiral on the unit disk with equal-area
/// rings, lifted onto the hemisphere (Malley's method). The seed shifts the spiral's angle.
std::vector<Dir> baseDirections(int n, uint64_t seed) {
  const double shift = unit(splitmix64(seed ^ splitmix64(static_cast<uint64_t>(n) + 0x5EED)));
  std::vector<Dir> dirs(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double u = (k + 0.5) / n;
    const double r = std::sqrt(u);
    const double phi = kTwoPi * std::fmod(k * kGoldenFraction + shift, 1.0);
    dirs[static_cast<std::size_t>(k)] = {r * std::cos(phi), r * std::sin(phi), std::sqrt(1.0 - u)};
  }
  return dirs;
}

void validate(const Grid<float>& height, int raysPerSample) {
  if (raysPerSample < 1 || raysPerSample > kMaxRays) {
    throw InputError("rays", "must be in [1, " + std::to_string(kMaxRays) + "], got " + std::to_string(raysPerSample));
  }
  const GridGeometry& g = height.geometry();
  if (g.nx <= 0 || g.ny <= 0 || height.size() != g.count()) {
    throw InputError("height", "height grid is empty (" + std::to_string(g.nx) + " x " + std::to_string(g.ny) + ")");
  }
  if (!(std::isfinite(g.cellSize.x) && std::isfinite(g.cellSize.y) && g.cellSize.x > 0 && g.cellSize.y > 0)) {
    throw InputError("cell_size", "cell size must be positive and finite, got (" + std::to_string(g.cellSize.x) + ", " +
                                      std::to_string(g.cellSize.y) + ")");
  }
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      if (!std::isfinite(height(i, j))) {
        throw InputError("height", "height at (" + std::to_string(i) + ", " + std::to_string(j) + ") is not finite");
      }
    }
  }
}

}  // namespace

Grid<float> skyExposure(const Grid<float>& height, int raysPerSample, uint64_t seed) {
  validate(height, raysPerSample);
  const GridGeometry& g = height.geometry();
  Grid<float> exposure(g, 1.0f);
  if (g.nx < 2 || g.ny < 2) return exposure;  // no surface cell: nothing can hide the sky

  // Rays are traced in local coordinates (origin at sample (0,0), heights about the mid height)
  // so that float precision does not depend on where the island sits in the world.
  const auto [minIt, maxIt] = std::minmax_element(height.values().begin(), height.values().end());
  const double zRef = 0.5 * (double(*minIt) + double(*maxIt));
  GridGeometry lg = g;
  lg.origin = {0.0, 0.0};
  Grid<float> local(lg);
  for (std::size_t k = 0; k < local.size(); ++k) local.values()[k] = static_cast<float>(height.values()[k] - zRef);
  const TriangleMesh tri = heightFieldMesh(local);

  const double extent = std::max({(g.nx - 1) * g.cellSize.x, (g.ny - 1) * g.cellSize.y, double(*maxIt) - zRef});
  const double eps = 1e-3 * std::min(g.cellSize.x, g.cellSize.y) + 1e-6 * extent;

  const detail::EmbreeScene scene(tri.positions.data(), tri.positions.size() / 3, tri.triangles.data(), tri.triangles.size() / 3,
                                  false);
  const std::vector<Dir> dirs = baseDirections(raysPerSample, seed);
  const uint64_t seedHash = splitmix64(seed);
  const int nx = g.nx;
  tbb::parallel_for(tbb::blocked_range<int>(0, g.ny), [&](const tbb::blocked_range<int>& rows) {
    for (int j = rows.begin(); j != rows.end(); ++j) {
      for (int i = 0; i < nx; ++i) {
        const std::size_t v = static_cast<std::size_t>(j) * nx + i;
        const float org[3] = {tri.positions[3 * v], tri.positions[3 * v + 1], static_cast<float>(tri.positions[3 * v + 2] + eps)};
        const uint64_t h = splitmix64(seedHash ^ splitmix64((static_cast<uint64_t>(j) << 32) | static_cast<uint32_t>(i)));
        const double theta = kTwoPi * unit(h);
        const double c = std::cos(theta), s = std::sin(theta);
        int visible = 0;
        for (const Dir& d : dirs) {
          const float dir[3] = {static_cast<float>(d.x * c - d.y * s), static_cast<float>(d.x * s + d.y * c),
                                static_cast<float>(d.z)};
          if (!scene.occluded(org, dir, 0.0f, std::numeric_limits<float>::infinity())) ++visible;
        }
        exposure(i, j) = static_cast<float>(static_cast<double>(visible) / raysPerSample);
      }
    }
  });
  return exposure;
}

}  // namespace Atoll::terrain
