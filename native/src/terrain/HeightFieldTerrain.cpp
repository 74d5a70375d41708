/// @file HeightFieldTerrain.cpp
/// @brief Bilinear height surfaces: intersection, normals, the normalised eq. 5.11 kernel; and
/// the height-field terrain built on them.
#include "atoll/terrain/HeightFieldTerrain.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "atoll/core/Error.h"

namespace Atoll::terrain {
namespace {

/// Clamps a real index to [lo - 1, hi + 1] before converting it, so huge values cannot overflow.
int clampIndex(double v, int lo, int hi) { return static_cast<int>(std::clamp(v, double(lo) - 1.0, double(hi) + 1.0)); }

}  // namespace

void validateHeightGrid(const Grid<float>& grid, const std::string& field) {
  const GridGeometry& g = grid.geometry();
  if (g.nx < 2 || g.ny < 2 || grid.size() != g.count()) {
    throw InputError(field, "the grid needs at least 2 x 2 samples, got " + std::to_string(g.nx) + " x " + std::to_string(g.ny));
  }
  if (!(std::isfinite(g.cellSize.x) && std::isfinite(g.cellSize.y) && g.cellSize.x > 0 && g.cellSize.y > 0)) {
    throw InputError(field + ".geometry.cellSize", "cell size must be positive and finite, got (" + valueText(g.cellSize.x) +
                                                       ", " + valueText(g.cellSize.y) + ")");
  }
  if (!isFinite(g.origin)) {
    throw InputError(field + ".geometry.origin",
                     "origin must be finite, got (" + valueText(g.origin.x) + ", " + valueText(g.origin.y) + ")");
  }
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      if (!std::isfinite(grid(i, j))) {
        throw InputError(field, "value at (" + std::to_string(i) + ", " + std::to_string(j) + ") is " + valueText(grid(i, j)) +
                                    ", not finite");
      }
    }
  }
}

void validateChange(const Vec3& center, double radius, double volume) {
  if (!(std::isfinite(center.x) && std::isfinite(center.y) && std::isfinite(center.z))) {
    throw InputError("center", "centre must be finite, got (" + valueText(center.x) + ", " + valueText(center.y) + ", " +
                                   valueText(center.z) + ")");
  }
  if (!(std::isfinite(radius) && radius > 0.0)) {
    throw InputError("radius", "radius must be positive and finite, got " + valueText(radius));
  }
  if (!std::isfinite(volume)) throw InputError("volume", "volume must be finite, got " + valueText(volume));
}

// ---------------------------------------------------------------------------------------------
// HeightSurface

HeightSurface::HeightSurface(Grid<float> height) : height_(std::move(height)) {
  const GridGeometry& g = height_.geometry();
  nx_ = g.nx;
  ny_ = g.ny;
  cellX_ = g.cellSize.x;
  cellY_ = g.cellSize.y;
  invCellX_ = 1.0 / cellX_;
  invCellY_ = 1.0 / cellY_;
  minX_ = g.origin.x;
  minY_ = g.origin.y;
  maxX_ = g.position(nx_ - 1, ny_ - 1).x;
  maxY_ = g.position(nx_ - 1, ny_ - 1).y;
  lastX_ = nx_ - 1;
  lastY_ = ny_ - 1;
  maxHeight_ = -std::numeric_limits<float>::infinity();
  for (float h : height_.values()) maxHeight_ = std::max(maxHeight_, h);
}

double HeightSurface::diagonal() const { return std::hypot(maxX_ - minX_, maxY_ - minY_); }

std::optional<GroundHit> HeightSurface::intersect(const Vec3& a, const Vec3& b) const {
  // Fast rejection: entirely above every sample (the common case of a falling particle).
  if (a.z > maxHeight_ && b.z > maxHeight_) return std::nullopt;
  const Vec3 d = b - a;
  double t0 = 0.0, t1 = 1.0;
  const bool aIn = a.x >= minX_ && a.x <= maxX_ && a.y >= minY_ && a.y <= maxY_;
  const bool bIn = b.x >= minX_ && b.x <= maxX_ && b.y >= minY_ && b.y <= maxY_;
  if (!(aIn && bIn)) {
    if (!(std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z) && std::isfinite(b.x) && std::isfinite(b.y) &&
          std::isfinite(b.z))) {
      return std::nullopt;
    }
    // Clip to the grid's rectangle (slabs).
    const double lo[2] = {minX_, minY_}, hi[2] = {maxX_, maxY_};
    const double o[2] = {a.x, a.y}, v[2] = {d.x, d.y};
    for (int k = 0; k < 2; ++k) {
      if (v[k] == 0.0) {
        if (o[k] < lo[k] || o[k] > hi[k]) return std::nullopt;
        continue;
      }
      double ta = (lo[k] - o[k]) / v[k], tb = (hi[k] - o[k]) / v[k];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (!(t0 <= t1)) return std::nullopt;
  }
  // Steps of at most half a cell along X and along Y.
  const double cells = std::max(std::abs(d.x) * invCellX_, std::abs(d.y) * invCellY_) * (t1 - t0);
  const int steps = std::max(1, static_cast<int>(std::ceil(2.0 * cells)));
  auto gap = [&](double t) {
    const Vec3 p = a + d * t;
    return p.z - height(p.x, p.y);
  };
  // Refined down to 1e-4 of the smaller cell edge along the segment or 1e-6 of it vertically.
  const double length = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
  const double cell = std::min(cellX_, cellY_);
  const double tol = length > 0.0 ? 1e-4 * cell / length : 1.0;
  const auto t = detail::marchEntry(gap, t0, t1, steps, tol, 1e-6 * cell);
  if (!t) return std::nullopt;
  const Vec3 p = a + d * *t;
  return GroundHit{p, normal(p), *t};
}

Vec3 HeightSurface::normal(const Vec3& p) const {
  const double x = std::clamp(p.x, minX_, maxX_), y = std::clamp(p.y, minY_, maxY_);
  const double xm = std::max(minX_, x - cellX_), xp = std::min(maxX_, x + cellX_);
  const double ym = std::max(minY_, y - cellY_), yp = std::min(maxY_, y + cellY_);
  const double hx = (height(xp, y) - height(xm, y)) / (xp - xm);
  const double hy = (height(x, yp) - height(x, ym)) / (yp - ym);
  const Vec3 n(-hx, -hy, 1.0);
  if (!(std::isfinite(hx) && std::isfinite(hy))) return Vec3(0.0, 0.0, 1.0);
  return n / std::sqrt(hx * hx + hy * hy + 1.0);
}

bool HeightSurface::kernel(const Vec3& center, double radius, std::vector<KernelCell>& out) const {
  out.clear();
  const int i0 = std::max(0, clampIndex(std::ceil((center.x - radius - minX_) * invCellX_), 0, nx_ - 1));
  const int i1 = std::min(nx_ - 1, clampIndex(std::floor((center.x + radius - minX_) * invCellX_), 0, nx_ - 1));
  const int j0 = std::max(0, clampIndex(std::ceil((center.y - radius - minY_) * invCellY_), 0, ny_ - 1));
  const int j1 = std::min(ny_ - 1, clampIndex(std::floor((center.y + radius - minY_) * invCellY_), 0, ny_ - 1));
  const double r2 = radius * radius;
  double sum = 0.0;
  for (int j = j0; j <= j1; ++j) {
    const double dy = minY_ + j * cellY_ - center.y;
    for (int i = i0; i <= i1; ++i) {
      const double dx = minX_ + i * cellX_ - center.x;
      const double d2 = dx * dx + dy * dy;
      if (d2 < r2) {
        const double w = std::sqrt(r2 - d2);
        out.push_back({static_cast<std::size_t>(j) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(i), w});
        sum += w;
      }
    }
  }
  if (sum > 0.0) {
    const double inv = 1.0 / sum;
    for (KernelCell& c : out) c.share *= inv;
    return true;
  }
  out.clear();
  // Smaller than a cell and between samples: the four samples around the centre, bilinearly.
  if (!(center.x >= minX_ && center.x <= maxX_ && center.y >= minY_ && center.y <= maxY_)) return false;
  const double fx = std::min((center.x - minX_) * invCellX_, lastX_);
  const double fy = std::min((center.y - minY_) * invCellY_, lastY_);
  const int bi = std::min(static_cast<int>(fx), nx_ - 2), bj = std::min(static_cast<int>(fy), ny_ - 2);
  const double tx = fx - bi, ty = fy - bj;
  const double w[4] = {(1 - tx) * (1 - ty), tx * (1 - ty), (1 - tx) * ty, tx * ty};
  const std::size_t base = static_cast<std::size_t>(bj) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(bi);
  const std::size_t idx[4] = {base, base + 1, base + nx_, base + nx_ + 1};
  for (int k = 0; k < 4; ++k) {
    if (w[k] > 0.0) out.push_back({idx[k], w[k]});
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// HeightFieldTerrain

HeightFieldTerrain::HeightFieldTerrain(Grid<float> height, std::optional<double> floorHeight, std::optional<double> headroom) {
  validateHeightGrid(height, "height");
  float lowest = std::numeric_limits<float>::infinity();
  for (float h : height.values()) lowest = std::min(lowest, h);
  if (floorHeight) {
    if (!std::isfinite(*floorHeight))
      throw InputError("floorHeight", "floor height must be finite, got " + valueText(*floorHeight));
    if (*floorHeight > lowest) {
      throw InputError("floorHeight",
                       "floor height " + valueText(*floorHeight) + " m is above the lowest sample " + valueText(lowest) + " m");
    }
    floorF_ = static_cast<float>(*floorHeight);
    if (floorF_ > lowest) floorF_ = lowest;
  } else {
    floorF_ = static_cast<float>(double(lowest) - 1.0);
  }
  floor_ = floorF_;
  surface_ = HeightSurface(std::move(height));
  if (headroom) {
    if (!(std::isfinite(*headroom) && *headroom >= 0.0)) {
      throw InputError("headroom", "headroom must be finite and >= 0, got " + valueText(*headroom));
    }
    headroom_ = *headroom;
  } else {
    headroom_ = std::max(1.0, surface_.diagonal());
  }
  const GridGeometry& g = surface_.grid().geometry();
  erosion_ = Grid<float>(g, 0.0f);
  deposition_ = Grid<float>(g, 0.0f);
  bounds_.min = Vec3(surface_.minX(), surface_.minY(), floor_);
  bounds_.max = Vec3(surface_.maxX(), surface_.maxY(), double(surface_.maxHeight()) + headroom_);
}

double HeightFieldTerrain::applyChange(const Vec3& center, double radius, double volume) {
  validateChange(center, radius, volume);
  if (volume == 0.0) return 0.0;
  thread_local std::vector<KernelCell> cells;  // per thread: changes in disjoint tiles run concurrently
  if (!surface_.kernel(center, radius, cells)) return 0.0;
  const double scale = volume / surface_.cellArea();
  float* h = surface_.data();
  float* ero = erosion_.data();
  float* dep = deposition_.data();
  double applied = 0.0;  // [m], summed over samples
  for (const KernelCell& c : cells) {
    const float old = h[c.index];
    float now = static_cast<float>(double(old) + scale * c.share);
    if (now < floorF_) now = floorF_;
    const double dh = double(now) - double(old);
    h[c.index] = now;
    applied += dh;
    if (dh < 0.0) {
      ero[c.index] += static_cast<float>(-dh);
    } else {
      dep[c.index] += static_cast<float>(dh);
      surface_.raiseMax(now);
    }
  }
  return applied * surface_.cellArea();
}

double HeightFieldTerrain::matterVolume() const {
  double sum = 0.0;
  for (float h : surface_.grid().values()) sum += double(h) - floor_;
  return sum * surface_.cellArea();
}

}  // namespace Atoll::terrain

namespace Atoll::terrain {

double HeightFieldTerrain::matterNear(const Vec3& center, double radius, const Vec3& /*normal*/) const {
  thread_local std::vector<KernelCell> cells;
  if (!surface_.kernel(center, radius, cells)) return 0.0;
  const float* h = surface_.grid().data();
  double sum = 0.0;
  for (const KernelCell& c : cells) sum += std::max(0.0, double(h[c.index]) - floor_);
  return sum * surface_.cellArea();
}

TerrainState HeightFieldTerrain::state(const Grid3Geometry&) const {
  TerrainState s;
  s.height = heights();
  s.erosion = erosion();
  s.deposition = deposition();
  return s;
}

double HeightFieldTerrain::hardness(const Vec3& p) const {
  if (hardness_.size() == 0) return 1.0;
  const GridGeometry& g = surface_.grid().geometry();
  const double fx = std::clamp((p.x - g.origin.x) / g.cellSize.x, 0.0, double(g.nx - 1));
  const double fy = std::clamp((p.y - g.origin.y) / g.cellSize.y, 0.0, double(g.ny - 1));
  if (!(std::isfinite(fx) && std::isfinite(fy))) return 1.0;
  const int i = std::min(static_cast<int>(fx), g.nx - 2), j = std::min(static_cast<int>(fy), g.ny - 2);
  const double u = fx - i, v = fy - j;
  const double a = hardness_(i, j), b = hardness_(i + 1, j), c = hardness_(i, j + 1), d = hardness_(i + 1, j + 1);
  return (1.0 - v) * ((1.0 - u) * a + u * b) + v * ((1.0 - u) * c + u * d);
}

void HeightFieldTerrain::setHardness(Grid<float> hardness) {
  const GridGeometry& g = surface_.grid().geometry();
  if (hardness.size() != 0 && (hardness.nx() != g.nx || hardness.ny() != g.ny))
    throw InputError("hardness", "must have the heights' " + std::to_string(g.nx) + " x " + std::to_string(g.ny) +
                                     " samples, got " + std::to_string(hardness.nx()) + " x " + std::to_string(hardness.ny()));
  for (float h : hardness.values()) {
    if (!(std::isfinite(h) && h > 0.0f)) throw InputError("hardness", "values must be finite and > 0, got " + valueText(h));
  }
  hardness_ = std::move(hardness);
}

}  // namespace Atoll::terrain
