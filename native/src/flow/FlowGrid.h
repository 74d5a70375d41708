#pragma once
/// @file FlowGrid.h
/// @brief Private to src/flow: the checks and the interpolation the gridded fields share
/// (StrokeFlow's raster, GridFlow, TerrainWindFlow, StableFluids' faces).
#include <algorithm>
#include <cmath>
#include <string>

#include "atoll/core/Error.h"
#include "atoll/core/Grid3.h"
#include "atoll/core/Vec3.h"

namespace Atoll::flow::detail {

inline bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
inline std::string str(double v) { return std::to_string(v); }

// A grid of samples or cells: at least minSize along every axis, a positive finite voxel size,
// a finite origin; errors name `field`.
inline void checkGeometry3(const Grid3Geometry& g, const std::string& field, int minSize) {
  if (g.nx < minSize || g.ny < minSize || g.nz < minSize)
    throw InputError(field, "sizes must be >= " + std::to_string(minSize) + ", got " + std::to_string(g.nx) + " x " +
                                std::to_string(g.ny) + " x " + std::to_string(g.nz));
  if (!(g.voxelSize > 0.0) || !std::isfinite(g.voxelSize))
    throw InputError(field + ".voxelSize", "must be positive and finite, got " + str(g.voxelSize));
  if (!finite(g.origin)) throw InputError(field + ".origin", "must be finite");
}

// Index coordinate of x along an axis of n samples: cell i0 and fraction f, clamped to the samples.
inline void clampedAxis(double x, int n, int& i0, double& f) {
  if (n < 2) {
    i0 = 0;
    f = 0.0;
    return;
  }
  const double c = x >= 0.0 ? std::min(x, n - 1.0) : 0.0;  // NaN too: never an int from NaN
  i0 = std::min(static_cast<int>(c), n - 2);
  f = c - i0;
}

template <class T>
inline T lerp(const T& a, const T& b, double f) {
  return a + (b - a) * f;  // exact where a == b
}

// Trilinear interpolation of a dense grid at index coordinates (x, y, z), clamped to the samples.
template <class T>
inline T trilinear(const Grid3<T>& g, double x, double y, double z) {
  const Grid3Geometry& geo = g.geometry();
  int i, j, k;
  double fx, fy, fz;
  clampedAxis(x, geo.nx, i, fx);
  clampedAxis(y, geo.ny, j, fy);
  clampedAxis(z, geo.nz, k, fz);
  const std::size_t sx = geo.nx > 1 ? 1 : 0;
  const std::size_t sy = geo.ny > 1 ? std::size_t(geo.nx) : 0;
  const std::size_t sz = geo.nz > 1 ? std::size_t(geo.nx) * std::size_t(geo.ny) : 0;
  const T* p = g.data() + geo.index(i, j, k);
  const T c00 = lerp(p[0], p[sx], fx), c10 = lerp(p[sy], p[sy + sx], fx);
  const T c01 = lerp(p[sz], p[sz + sx], fx), c11 = lerp(p[sz + sy], p[sz + sy + sx], fx);
  return lerp(lerp(c00, c10, fy), lerp(c01, c11, fy), fz);
}

}  // namespace Atoll::flow::detail
