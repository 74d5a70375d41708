#pragma once
/// @file HeightFieldTerrain.h
/// @brief Height fields as erodible terrains (thesis §5.5.1, eq. 5.11), and the bilinear surface
/// geometry (lookup, segment intersection, normal, the normalised half-sphere kernel) that the
/// 2.5D representations share.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "atoll/core/Grid.h"
#include "atoll/core/Vec3.h"
#include "atoll/terrain/ErodibleTerrain.h"

namespace Atoll::terrain {

/// @brief One sample touched by a change, with its share of the change (shares sum to 1).
struct KernelCell {
  std::size_t index = 0;  ///< row-major sample index (j * nx + i)
  double share = 0.0;     ///< fraction of the change's volume given to this sample [1]
};

/// @brief A bilinear height surface z = h(x, y) over a 2D grid of samples [m]: the geometry
/// shared by the 2.5D terrains. Sample (i, j) lies at geometry().position(i, j). Outside the
/// grid's rectangle the height is the clamped edge value, but the ground only exists over the
/// rectangle (intersections are searched there only). Const methods are safe for concurrent use.
class HeightSurface {
 public:
  HeightSurface() = default;
  /// @brief Takes a validated grid (at least 2 x 2 samples, positive cell size, finite heights).
  explicit HeightSurface(Grid<float> height);

  /// @brief The samples [m].
  const Grid<float>& grid() const { return height_; }
  /// @brief Mutable samples for the owning terrain; call raiseMax() with every raised value.
  float* data() { return height_.data(); }
  /// @brief Keeps maxHeight() an upper bound after a sample was set to `h` [m].
  /// Safe to call concurrently (changes in disjoint tiles); a maximum is order-independent.
  void raiseMax(float h) {
    std::atomic_ref<float> top(maxHeight_);
    float now = top.load(std::memory_order_relaxed);
    while (h > now && !top.compare_exchange_weak(now, h, std::memory_order_relaxed)) {
    }
  }
  /// @brief An upper bound of every sample [m] (exact until samples are lowered).
  float maxHeight() const { return maxHeight_; }
  /// @brief Area a sample stands for, cellSize.x * cellSize.y [m^2].
  double cellArea() const { return cellX_ * cellY_; }
  /// @brief How far a change of `radius` on these samples reaches (ErodibleTerrain::changeReach):
  /// max(radius, a cell's diagonal) along X and Y (the kernel's samples, or the four around the
  /// centre); unbounded along Z (a change moves whole columns) [m].
  Vec3 changeReach(double radius) const {
    const double r = std::max(radius, std::hypot(cellX_, cellY_));
    return Vec3(r, r, std::numeric_limits<double>::infinity());
  }
  /// @brief Lower corner of the grid's rectangle (sample (0, 0)) [m].
  double minX() const { return minX_; }
  double minY() const { return minY_; }  ///< see minX
  double maxX() const { return maxX_; }  ///< upper corner (sample (nx-1, ny-1)) [m]
  double maxY() const { return maxY_; }  ///< see maxX
  /// @brief Horizontal diagonal of the grid's rectangle [m].
  double diagonal() const;

  /// @brief Bilinear height at world (x, y) [m], clamped to the grid's edges (NaN reads sample 0).
  double height(double x, double y) const {
    const double fx = std::max(0.0, std::min((x - minX_) * invCellX_, lastX_));
    const double fy = std::max(0.0, std::min((y - minY_) * invCellY_, lastY_));
    const int i0 = std::min(static_cast<int>(fx), nx_ - 2);
    const int j0 = std::min(static_cast<int>(fy), ny_ - 2);
    const double tx = fx - i0, ty = fy - j0;
    const float* r0 = height_.data() + static_cast<std::size_t>(j0) * static_cast<std::size_t>(nx_) + i0;
    const float* r1 = r0 + nx_;
    const double a = r0[0] + (double(r0[1]) - r0[0]) * tx;
    const double b = r1[0] + (double(r1[1]) - r1[0]) * tx;
    return a + (b - a) * ty;
  }

  /// @brief First entry of the segment a -> b below the surface (z <= h), searched over the
  /// grid's rectangle in steps of at most half a cell along X and Y, then refined in the
  /// bracketing step (Illinois regula falsi, a safeguarded bisection) until the point is within
  /// 1e-6 cell below the surface or the bracket is 1e-4 cell long. The hit point is on or just
  /// below the surface (z <= h). No allocation.
  std::optional<GroundHit> intersect(const Vec3& a, const Vec3& b) const;
  /// @brief Unit upward normal from central differences (one cell either side, one-sided at
  /// the grid's edges) of the bilinear height at (p.x, p.y).
  Vec3 normal(const Vec3& p) const;

  /// @brief The samples a change at `center` with `radius` [m] touches and their shares (eq.
  /// 5.11 normalised on the grid): the samples at horizontal distance d < radius, weighted by
  /// sqrt(radius^2 - d^2) / sum. When none lies within the radius but the centre is over the
  /// grid, the four samples around it with bilinear weights. Fills `out` (cleared first);
  /// returns false when nothing is touched (centre off the grid and no sample within radius).
  bool kernel(const Vec3& center, double radius, std::vector<KernelCell>& out) const;

 private:
  Grid<float> height_;
  int nx_ = 0, ny_ = 0;
  double minX_ = 0, minY_ = 0, maxX_ = 0, maxY_ = 0;
  double cellX_ = 1, cellY_ = 1, invCellX_ = 1, invCellY_ = 1;
  double lastX_ = 0, lastY_ = 0;  // nx - 1, ny - 1
  float maxHeight_ = 0;
};

namespace detail {
/// @brief Refines a bracketed entry: gap(lo) = gLo > 0 >= gap(hi) = gHi (gap > 0 outside the
/// ground). Illinois regula falsi, falling back to bisection; stops when the bracket is shorter
/// than tTol or gap(hi) >= -gapTol. Returns hi (inside or on the ground).
template <class Gap>
double refineEntry(const Gap& gap, double lo, double hi, double gLo, double gHi, double tTol, double gapTol) {
  int side = 0;
  for (int it = 0; it < 60 && hi - lo > tTol && gHi < -gapTol; ++it) {
    double mid = hi - gHi * (hi - lo) / (gHi - gLo);
    if (!(mid > lo && mid < hi)) mid = 0.5 * (lo + hi);
    const double gm = gap(mid);
    if (gm <= 0.0) {
      hi = mid;
      gHi = gm;
      if (side == -1) gLo *= 0.5;
      side = -1;
    } else {
      lo = mid;
      gLo = gm;
      if (side == 1) gHi *= 0.5;
      side = 1;
    }
  }
  return hi;
}

/// @brief First entry into the ground along t in [t0, t1], marched in `steps` equal steps
/// (gap > 0 outside) and refined in the bracketing step with refineEntry(tTol, gapTol).
/// Returns t0 if gap(t0) <= 0 already; nothing if the ground is never entered.
template <class Gap>
std::optional<double> marchEntry(const Gap& gap, double t0, double t1, int steps, double tTol, double gapTol) {
  double tPrev = t0;
  double gPrev = gap(t0);
  if (gPrev <= 0.0) return t0;
  const double dt = (t1 - t0) / steps;
  for (int s = 1; s <= steps; ++s) {
    const double t = (s == steps) ? t1 : t0 + dt * s;
    const double g = gap(t);
    if (g <= 0.0) return refineEntry(gap, tPrev, t, gPrev, g, tTol, gapTol);
    tPrev = t;
    gPrev = g;
  }
  return std::nullopt;
}
}  // namespace detail

/// @brief Throws InputError(field, ...) unless the grid has at least 2 x 2 samples, a positive
/// finite cell size, a finite origin and finite samples (the message names the bad value).
void validateHeightGrid(const Grid<float>& grid, const std::string& field);
/// @brief Throws InputError unless center and volume are finite and radius positive and finite.
void validateChange(const Vec3& center, double radius, double volume);

/// @brief A height field h(i, j) [m] over a regular grid, eroded with the normalised half-sphere
/// kernel of eq. 5.11.
///
/// Matter: every sample stands for a column of cellArea() between floorHeight() (the bottom of
/// the erodible bedrock) and its height; matterVolume() = sum (h - floor) * cellArea. A change
/// of volume Q at c with radius R sets dh = Q / cellArea * s(i, j) with the shares s of
/// HeightSurface::kernel(), so sum dh * cellArea = Q on the discrete grid. (Eq. 5.11's
/// continuous kernel Q / (2/3 pi R^3) sqrt(R^2 - d^2) integrates to Q only in the limit of
/// small cells; sampled on a grid it gives a different total, by tens of percent when R is a
/// few cells, so the kernel's shape is kept and its scale normalised.) Removal stops at the
/// floor. Heights are stored as float; the volume applyChange() returns is computed from the
/// stored floats, so it matches the change of matterVolume() to double precision and may
/// differ from the request by the float rounding of the heights (about 1e-7 of |h| per sample).
///
/// Bounds: X and Y the grid's rectangle (sample centres), Z from floorHeight() to the initial
/// maximum height + headroom() (default: the grid's horizontal diagonal, at least 1 m).
class HeightFieldTerrain final : public ErodibleTerrain {
 public:
  /// @brief Wraps heights [m]; sample (i, j) at height.geometry().position(i, j), Z up.
  /// @param floorHeight bottom of the erodible matter [m], at most the lowest sample (default:
  ///        the lowest sample - 1 m); rounded to float.
  /// @param headroom space above the highest sample inside bounds() [m], >= 0 (default: the
  ///        grid's horizontal diagonal, at least 1 m).
  /// @throws InputError on an empty (< 2 x 2) grid, a non-positive or non-finite cell size,
  ///         non-finite heights, a floor above the lowest sample or a bad headroom.
  explicit HeightFieldTerrain(Grid<float> height, std::optional<double> floorHeight = std::nullopt,
                              std::optional<double> headroom = std::nullopt);

  double contactVolume(double radius) const override { return halfSphereVolume(radius); }
  Box3 bounds() const override { return bounds_; }
  /// @brief p.z < h(p.x, p.y).
  bool inside(const Vec3& p) const override { return p.z < surface_.height(p.x, p.y); }
  std::optional<GroundHit> intersect(const Vec3& a, const Vec3& b) const override { return surface_.intersect(a, b); }
  Vec3 normal(const Vec3& p) const override { return surface_.normal(p); }
  /// @brief Adds (volume > 0) or removes (volume < 0) matter [m^3] with eq. 5.11's kernel,
  /// normalised; returns the volume actually added (negative: removed) [m^3].
  /// @throws InputError on a non-finite centre or volume or a non-positive radius.
  double applyChange(const Vec3& center, double radius, double volume) override;
  /// @brief Matter within the change kernel around `center` [m^3] (see ErodibleTerrain).
  double matterNear(const Vec3& center, double radius, const Vec3& normal) const override;
  /// @brief The ground's resistance at p: the hardness grid (setHardness()) sampled bilinearly at
  /// (p.x, p.y), clamped to its edges; 1 (reference rock) without one.
  double hardness(const Vec3& p) const override;
  /// @brief Gives the ground a hardness per sample (1 = reference rock, larger = harder), e.g. the
  /// ecosystem's materials (ecosystem/ErosionCoupling.h); empty: none.
  /// @throws InputError "hardness" for a grid of other dimensions than the heights' or values
  /// that are not finite and > 0.
  void setHardness(Grid<float> hardness);
  /// @brief The hardness per sample; empty when none was given.
  const Grid<float>& hardnessGrid() const { return hardness_; }
  /// @brief See HeightSurface::changeReach.
  Vec3 changeReach(double radius) const override { return surface_.changeReach(radius); }
  /// @brief sum (h - floorHeight) * cellArea [m^3].
  double matterVolume() const override;
  std::string name() const override { return "height field"; }
  TerrainState state(const Grid3Geometry& voxels) const override;

  /// @brief Bilinear height at world (x, y) [m] (inline, clamped to the grid's edges).
  double height(double x, double y) const { return surface_.height(x, y); }
  /// @brief The current heights [m].
  const Grid<float>& heights() const { return surface_.grid(); }
  /// @brief Per sample, the total height removed by detachment so far [m], >= 0.
  const Grid<float>& erosion() const { return erosion_; }
  /// @brief Per sample, the total height added by deposition so far [m], >= 0.
  const Grid<float>& deposition() const { return deposition_; }
  /// @brief Bottom of the erodible matter [m].
  double floorHeight() const { return floor_; }
  /// @brief Space above the initial highest sample inside bounds() [m].
  double headroom() const { return headroom_; }
  /// @brief Area each sample stands for [m^2].
  double cellArea() const { return surface_.cellArea(); }
  /// @brief The shared surface geometry (for callers that want the inline queries).
  const HeightSurface& surface() const { return surface_; }

 private:
  HeightSurface surface_;
  Grid<float> erosion_, deposition_;
  Grid<float> hardness_;  // per sample; empty: 1 everywhere
  double floor_ = 0.0;
  float floorF_ = 0.0f;
  double headroom_ = 0.0;
  Box3 bounds_;
};

}  // namespace Atoll::terrain
