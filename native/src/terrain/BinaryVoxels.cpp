/// @file BinaryVoxels.cpp
/// @brief Occupancy voxels with hit counters (eq. 5.16), DDA intersection, gradient normals.
#include "atoll/terrain/BinaryVoxels.h"

#include <atomic>
#include <cmath>
#include <limits>
#include <utility>

#include "atoll/core/Error.h"
#include "atoll/terrain/HeightFieldTerrain.h"

namespace Atoll::terrain {

BinaryVoxels::BinaryVoxels(Grid3<std::uint8_t> occupancy, BinaryVoxelParams params, std::optional<Grid3<float>> hardness)
    : occupancy_(std::move(occupancy)), params_(params), hardness_(std::move(hardness)) {
  const Grid3Geometry& g = occupancy_.geometry();
  validateVoxelGeometry(g, occupancy_.size(), "occupancy");
  if (!(std::isfinite(params_.hitsPerVoxel) && params_.hitsPerVoxel > 0.0)) {
    throw InputError("params.hitsPerVoxel",
                     "hits per voxel must be positive and finite, got " + std::to_string(params_.hitsPerVoxel));
  }
  if (params_.criticalHits <= 0) {
    throw InputError("params.criticalHits", "critical hit count must be positive, got " + std::to_string(params_.criticalHits));
  }
  if (hardness_) validateVoxelHardness(*hardness_, g, "hardness");
  for (std::uint8_t& v : occupancy_.values()) {
    v = v != 0 ? 1 : 0;
    groundCount_ += v;
  }
  hits_ = Grid3<std::int32_t>(g, 0);
  lattice_ = VoxelLattice(g);
}

bool BinaryVoxels::inside(const Vec3& p) const {
  int i = 0, j = 0, k = 0;
  return lattice_.voxelOf(p, i, j, k) && occupancy_(i, j, k) != 0;
}

std::optional<GroundHit> BinaryVoxels::intersect(const Vec3& a, const Vec3& b) const {
  const Vec3 d = b - a;
  double t0 = 0.0, t1 = 1.0;
  if (!lattice_.clip(a, d, t0, t1)) return std::nullopt;
  const Grid3Geometry& g = occupancy_.geometry();
  const double vs = g.voxelSize;
  const Vec3 lo = lattice_.box().min;
  const Vec3 p0 = a + d * t0;
  const int n[3] = {g.nx, g.ny, g.nz};
  int idx[3];
  for (int axis = 0; axis < 3; ++axis) {
    idx[axis] = static_cast<int>(std::clamp(std::floor((p0[axis] - lo[axis]) / vs), 0.0, double(n[axis] - 1)));
  }
  const double length = std::sqrt(glm::dot(d, d));
  auto hit = [&](double t) {
    const double nudge = length > 0.0 ? 1e-6 * vs / length : 0.0;
    const double tt = std::min(t1, t + nudge);
    return GroundHit{a + d * tt, voxelNormal(idx[0], idx[1], idx[2]), tt};
  };
  if (occupancy_(idx[0], idx[1], idx[2])) return hit(t0);
  int step[3];
  double tMax[3], tDelta[3];
  const double inf = std::numeric_limits<double>::infinity();
  for (int axis = 0; axis < 3; ++axis) {
    if (d[axis] > 0.0) {
      step[axis] = 1;
      tMax[axis] = (lo[axis] + (idx[axis] + 1) * vs - a[axis]) / d[axis];
      tDelta[axis] = vs / d[axis];
    } else if (d[axis] < 0.0) {
      step[axis] = -1;
      tMax[axis] = (lo[axis] + idx[axis] * vs - a[axis]) / d[axis];
      tDelta[axis] = -vs / d[axis];
    } else {
      step[axis] = 0;
      tMax[axis] = inf;
      tDelta[axis] = inf;
    }
  }
  for (;;) {
    const int axis = tMax[0] < tMax[1] ? (tMax[0] < tMax[2] ? 0 : 2) : (tMax[1] < tMax[2] ? 1 : 2);
    const double t = tMax[axis];
    if (!(t <= t1)) return std::nullopt;
    idx[axis] += step[axis];
    if (idx[axis] < 0 || idx[axis] >= n[axis]) return std::nullopt;
    tMax[axis] += tDelta[axis];
    if (occupancy_(idx[0], idx[1], idx[2])) return hit(std::max(t, t0));
  }
}

Vec3 BinaryVoxels::voxelNormal(int i, int j, int k) const {
  const Grid3Geometry& g = occupancy_.geometry();
  Vec3 grad(0.0);
  for (int c = -1; c <= 1; ++c) {
    const int kk = std::clamp(k + c, 0, g.nz - 1);
    for (int b = -1; b <= 1; ++b) {
      const int jj = std::clamp(j + b, 0, g.ny - 1);
      for (int a = -1; a <= 1; ++a) {
        const int ii = std::clamp(i + a, 0, g.nx - 1);
        if (occupancy_(ii, jj, kk)) grad += Vec3(a, b, c);
      }
    }
  }
  const double len = std::sqrt(glm::dot(grad, grad));
  if (!(len > 0.0)) return Vec3(0.0, 0.0, 1.0);
  return -grad / len;
}

Vec3 BinaryVoxels::normal(const Vec3& p) const {
  const Grid3Geometry& g = occupancy_.geometry();
  const Vec3 f = (p - lattice_.box().min) / g.voxelSize;
  // The voxel containing p, clamped into the grid (max(0, min(v, hi)) also maps NaN to 0).
  auto cell = [](double v, int n) { return static_cast<int>(std::max(0.0, std::min(std::floor(v), double(n - 1)))); };
  return voxelNormal(cell(f.x, g.nx), cell(f.y, g.ny), cell(f.z, g.nz));
}

double BinaryVoxels::hardness(const Vec3& p) const {
  if (!hardness_) return 1.0;
  const VoxelLattice::Stencil s = lattice_.stencil(p);
  const std::uint8_t* occ = occupancy_.data();
  const float* hard = hardness_->data();
  const std::size_t corners[8] = {s.base,        s.base + s.sx,        s.base + s.sy,        s.base + s.sy + s.sx,
                                  s.base + s.sz, s.base + s.sz + s.sx, s.base + s.sz + s.sy, s.base + s.sz + s.sy + s.sx};
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t c : corners) {
    if (occ[c]) best = std::min(best, double(hard[c]));
  }
  if (best < std::numeric_limits<double>::infinity()) return best;
  int i = 0, j = 0, k = 0;
  if (lattice_.voxelOf(p, i, j, k)) return (*hardness_)(i, j, k);
  return hard[s.base];
}

double BinaryVoxels::applyChange(const Vec3& center, double radius, double volume) {
  validateChange(center, radius, volume);
  if (volume == 0.0) return 0.0;
  const VoxelBall ball = lattice_.ball(center, radius);
  const double sum = lattice_.ballWeightSum(ball);
  if (!(sum > 0.0)) return 0.0;
  const double scale = params_.hitsPerVoxel * std::abs(volume) / lattice_.voxelVolume() / sum;
  const std::int64_t sign = volume < 0.0 ? 1 : -1;  // erosion counts up, deposition down
  const double critical = params_.criticalHits;
  std::uint8_t* occ = occupancy_.data();
  std::int32_t* hits = hits_.data();
  const float* hard = hardness_ ? hardness_->data() : nullptr;
  std::int64_t flipped = 0;  // voxels that became ground minus voxels that became background
  // Only voxels with scale * w >= 1 get counts: none when scale < 1 (w <= 1), which is most
  // contacts; rows whose largest weight gets none are skipped whole.
  if (scale < 1.0) return 0.0;
  lattice_.forEachBallRow(ball, [&](std::size_t first, const double* w, int n, int, double rowMax) {
    if (scale * rowMax < 1.0) return;  // then scale * w < 1 for every w <= rowMax
    for (int m = 0; m < n; ++m) {
      const auto counts = static_cast<std::int64_t>(std::min(scale * w[m], 1073741824.0));  // floor: w >= 0
      if (counts < 1) continue;
      const std::size_t index = first + std::size_t(m);
      std::int64_t h = std::int64_t(hits[index]) + sign * counts;
      const double threshold = hard ? critical * hard[index] : critical;
      if (occ[index]) {
        h = std::max<std::int64_t>(0, h);
        if (double(h) > threshold) {
          occ[index] = 0;
          h = 0;
          --flipped;
        }
      } else {
        h = std::min<std::int64_t>(0, h);
        if (double(h) < -threshold) {
          occ[index] = 1;
          h = 0;
          ++flipped;
        }
      }
      hits[index] = static_cast<std::int32_t>(
          std::clamp<std::int64_t>(h, std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max()));
    }
  });
  if (flipped != 0) std::atomic_ref<std::int64_t>(groundCount_).fetch_add(flipped, std::memory_order_relaxed);
  return double(flipped) * lattice_.voxelVolume();
}

}  // namespace Atoll::terrain

namespace Atoll::terrain {

double BinaryVoxels::matterNear(const Vec3& center, double radius, const Vec3& /*normal*/) const {
  return lattice_.sumInBall(occupancy_.data(), center, radius) * lattice_.voxelVolume();  // occupancy is 0 or 1
}

TerrainState BinaryVoxels::state(const Grid3Geometry&) const {
  TerrainState s;
  Grid3<float> density(occupancy().geometry());
  for (std::size_t k = 0; k < density.size(); ++k) density.data()[k] = occupancy().data()[k] ? 1.0f : 0.0f;
  s.density = std::move(density);
  s.voxelMaterial = hardnessGrid();
  return s;
}

}  // namespace Atoll::terrain
