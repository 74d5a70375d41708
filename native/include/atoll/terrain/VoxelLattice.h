#pragma once
/// @file VoxelLattice.h
/// @brief The voxel index arithmetic that the voxel representations share: trilinear stencils,
/// segment clipping, and the eq. 5.15 ball of a change, evaluated from cached stencils.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "atoll/core/Grid3.h"
#include "atoll/core/Vec3.h"

namespace Atoll::terrain {

/// @brief The eq. 5.15 ball of one radius around a centre that lies at `offset` from the centre
/// of a base voxel: the voxels whose centres are closer than the radius, weighted w = 1 - d / R.
/// Offsets in voxels; the rows run along X, in Grid3 order.
struct BallStencil {
  struct Row {
    int dj = 0, dk = 0;      ///< the row's Y and Z offsets from the base voxel [voxels]
    int di0 = 0;             ///< X offset of its first voxel [voxels]
    int n = 0;               ///< voxels in the row (>= 1)
    std::size_t first = 0;   ///< index of its first weight in `weights`
    double maxWeight = 0.0;  ///< its largest weight
    double sum = 0.0;        ///< the sum of its weights, in order
  };
  std::vector<Row> rows;
  std::vector<double> weights;  ///< row by row, each >= 0
  double weightSum = 0.0;       ///< sum of the rows' sums, in order
  int reach = 0;                ///< largest |offset| of a voxel along any axis [voxels]
};

/// @brief Builds the stencil of radius `radiusVoxels` around `offset` [voxels]; with `lo` / `hi`
/// (per axis), only the voxel offsets within [lo, hi] (the part of the ball inside a grid).
BallStencil makeBallStencil(double radiusVoxels, const Vec3& offset, const int* lo = nullptr, const int* hi = nullptr);

class BallStencilCache;

/// @brief A change's ball placed on a lattice (see VoxelLattice::ball).
struct VoxelBall {
  static constexpr std::size_t kNone = ~std::size_t(0);
  const BallStencil* stencil = nullptr;  ///< null: only the voxel `single` (or nothing)
  int i = 0, j = 0, k = 0;               ///< the base voxel (may lie outside the grid)
  bool clipped = false;                  ///< part of the stencil lies outside the grid
  std::size_t single = kNone;            ///< Grid3 index of the lone voxel when stencil is null
  int singleK = 0;                       ///< its layer
};

/// @brief One voxel a volumetric change touches, with its eq. 5.15 weight.
struct VoxelWeight {
  std::size_t index = 0;  ///< Grid3 index of the voxel
  int k = 0;              ///< its layer (Z index)
  double weight = 0.0;    ///< 1 - d / R (d: distance of its centre to the change's centre) [1]
};

/// @brief Cached index arithmetic of a voxel grid whose voxel (i, j, k) is the cube of edge
/// voxelSize centred at geometry.position(i, j, k). Safe for concurrent use.
class VoxelLattice {
 public:
  VoxelLattice() = default;
  /// @brief Takes a validated geometry (see validateVoxelGeometry).
  explicit VoxelLattice(const Grid3Geometry& g);

  /// @brief The grid's geometry.
  const Grid3Geometry& geometry() const { return g_; }
  /// @brief The box covered by the voxel cubes [m].
  Box3 box() const { return {lo_, hi_}; }
  /// @brief Volume of one voxel [m^3].
  double voxelVolume() const { return g_.voxelSize * g_.voxelSize * g_.voxelSize; }

  /// @brief The eight samples around p for trilinear interpolation of voxel-centred values
  /// (clamped to the grid's edges; NaN reads voxel 0).
  struct Stencil {
    std::size_t base = 0;                ///< index of the lower corner sample
    std::size_t sx = 0, sy = 0, sz = 0;  ///< index offsets to the upper neighbours (0 on a 1-voxel axis)
    double tx = 0, ty = 0, tz = 0;       ///< fractions towards the upper neighbours [0, 1]
  };
  /// @brief Trilinear stencil at world point p.
  Stencil stencil(const Vec3& p) const {
    const double fx = std::max(0.0, std::min((p.x - g_.origin.x) * inv_, lastX_));
    const double fy = std::max(0.0, std::min((p.y - g_.origin.y) * inv_, lastY_));
    const double fz = std::max(0.0, std::min((p.z - g_.origin.z) * inv_, lastZ_));
    const int i = std::min(static_cast<int>(fx), topX_);
    const int j = std::min(static_cast<int>(fy), topY_);
    const int k = std::min(static_cast<int>(fz), topZ_);
    return {g_.index(i, j, k), sx_, sy_, sz_, fx - i, fy - j, fz - k};
  }
  /// @brief Trilinear interpolation of voxel-centred values `v` (Grid3 layout) at p.
  template <class T>
  double trilinear(const T* v, const Vec3& p) const {
    const Stencil s = stencil(p);
    const T* c = v + s.base;
    const double c00 = c[0] + (double(c[s.sx]) - c[0]) * s.tx;
    const double c10 = c[s.sy] + (double(c[s.sy + s.sx]) - c[s.sy]) * s.tx;
    const double c01 = c[s.sz] + (double(c[s.sz + s.sx]) - c[s.sz]) * s.tx;
    const double c11 = c[s.sz + s.sy] + (double(c[s.sz + s.sy + s.sx]) - c[s.sz + s.sy]) * s.tx;
    const double c0 = c00 + (c10 - c00) * s.ty;
    const double c1 = c01 + (c11 - c01) * s.ty;
    return c0 + (c1 - c0) * s.tz;
  }
  /// @brief Indices of the voxel whose cube contains p; false (indices untouched) outside the box.
  bool voxelOf(const Vec3& p, int& i, int& j, int& k) const;
  /// @brief Clips the parameter range [t0, t1] of a + t d to the box; false if it misses.
  bool clip(const Vec3& a, const Vec3& d, double& t0, double& t1) const;
  /// @brief The eq. 5.15 ball of a change at `center` with `radius` [m]: the voxels whose
  /// centres lie closer than `radius` to the centre snapped to the nearest quarter voxel, with
  /// weights 1 - d / radius; when there is none but the centre lies in the box, the voxel
  /// containing it with weight 1. Snapping makes the ball one of 64 stencils per radius, cached
  /// (up to 8 radii of up to ~60 000 voxels); other balls are built in a per-thread buffer that
  /// the next call on the same thread reuses. The result is the same either way.
  VoxelBall ball(const Vec3& center, double radius) const;
  /// @brief Calls row(firstIndex, weights, n, k, maxWeight) for each row of the ball inside the
  /// grid, in Grid3 order: n voxels from Grid3 index firstIndex along X, in layer k; maxWeight
  /// bounds the row's weights (those of the whole row, before clipping).
  template <class Row>
  void forEachBallRow(const VoxelBall& b, Row&& row) const {
    if (!b.stencil) {
      static constexpr double one = 1.0;
      if (b.single != VoxelBall::kNone) row(b.single, &one, 1, b.singleK, 1.0);
      return;
    }
    const double* w = b.stencil->weights.data();
    for (const BallStencil::Row& r : b.stencil->rows) {
      const int j = b.j + r.dj, k = b.k + r.dk;
      int i0 = b.i + r.di0, i1 = i0 + r.n - 1;
      std::size_t first = r.first;
      if (b.clipped) {
        if (j < 0 || j >= g_.ny || k < 0 || k >= g_.nz) continue;
        if (i0 < 0) {
          first += std::size_t(-i0);
          i0 = 0;
        }
        i1 = std::min(i1, g_.nx - 1);
        if (i0 > i1) continue;
      }
      row(g_.index(i0, j, k), w + first, i1 - i0 + 1, k, r.maxWeight);
    }
  }
  /// @brief Sum of the ball's weights inside the grid (in forEachBallRow order).
  double ballWeightSum(const VoxelBall& b) const;
  /// @brief The ball's voxels and weights (see ball()); fills `out` (cleared first), false when
  /// nothing is touched.
  bool ball(const Vec3& center, double radius, std::vector<VoxelWeight>& out) const;
  /// @brief Sum of values[index] over the ball's voxels (no weights, no allocation).
  template <class T>
  double sumInBall(const T* values, const Vec3& center, double radius) const {
    // Integer voxels (occupancy) sum exactly in an integer; others in ball order in double.
    using Sum = std::conditional_t<std::is_integral_v<T>, std::int64_t, double>;
    Sum sum = 0;
    forEachBallRow(ball(center, radius), [&](std::size_t first, const double*, int n, int, double) {
      const T* v = values + first;
      for (int m = 0; m < n; ++m) sum += static_cast<Sum>(v[m]);
    });
    return static_cast<double>(sum);
  }

 private:
  Grid3Geometry g_;
  Vec3 lo_{0.0}, hi_{0.0};
  double inv_ = 1.0;
  double lastX_ = 0, lastY_ = 0, lastZ_ = 0;  // n - 1 per axis
  int topX_ = 0, topY_ = 0, topZ_ = 0;        // highest lower-corner index per axis
  std::size_t sx_ = 0, sy_ = 0, sz_ = 0;
  std::shared_ptr<BallStencilCache> balls_;  // shared by copies: stencils depend on the radius in voxels only
};

/// @brief Throws InputError(field, ...) unless the geometry has at least one voxel per axis, a
/// positive finite voxel size, a finite origin and `valueCount` == its voxel count.
void validateVoxelGeometry(const Grid3Geometry& g, std::size_t valueCount, const std::string& field);
/// @brief Throws InputError unless `hardness` has geometry `g` and positive finite values.
void validateVoxelHardness(const Grid3<float>& hardness, const Grid3Geometry& g, const std::string& field);

}  // namespace Atoll::terrain
