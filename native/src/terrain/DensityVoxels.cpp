/// @file DensityVoxels.cpp
/// @brief Density voxels eroded with eq. 5.15.
#include "atoll/terrain/DensityVoxels.h"

#include <cmath>
#include <limits>
#include <utility>

#include "atoll/core/Error.h"
#include "atoll/terrain/HeightFieldTerrain.h"

namespace Atoll::terrain {
// ---------------------------------------------------------------------------------------------
// DensityVoxels

DensityVoxels::DensityVoxels(Grid3<float> density, std::optional<Grid3<float>> hardness)
    : density_(std::move(density)), hardness_(std::move(hardness)) {
  const Grid3Geometry& g = density_.geometry();
  validateVoxelGeometry(g, density_.size(), "density");
  for (int k = 0; k < g.nz; ++k) {
    for (int j = 0; j < g.ny; ++j) {
      for (int i = 0; i < g.nx; ++i) {
        const float v = density_(i, j, k);
        if (!(v >= 0.0f && v <= 1.0f)) {
          throw InputError("density", "density at " + indexText(i, j, k) + " is " + valueText(v) + ", outside [0, 1]");
        }
      }
    }
  }
  if (hardness_) validateVoxelHardness(*hardness_, g, "hardness");
  lattice_ = VoxelLattice(g);
  erosion_ = Grid3<float>(g, 0.0f);
  deposition_ = Grid3<float>(g, 0.0f);
}

std::optional<GroundHit> DensityVoxels::intersect(const Vec3& a, const Vec3& b) const {
  const Vec3 d = b - a;
  double t0 = 0.0, t1 = 1.0;
  if (!lattice_.clip(a, d, t0, t1)) return std::nullopt;
  const double inv = 1.0 / lattice_.geometry().voxelSize;
  const double voxels = std::max({std::abs(d.x), std::abs(d.y), std::abs(d.z)}) * inv * (t1 - t0);
  const int steps = std::max(1, static_cast<int>(std::ceil(2.0 * voxels)));
  auto gap = [&](double t) { return 0.5 - densityAt(a + d * t); };  // > 0 outside
  // Refined to 1e-4 voxel along the segment or a density 1e-6 above 0.5.
  const double length = std::sqrt(glm::dot(d, d));
  const double tol = length > 0.0 ? 1e-4 * lattice_.geometry().voxelSize / length : 1.0;
  const auto t = detail::marchEntry(gap, t0, t1, steps, tol, 1e-6);
  if (!t) return std::nullopt;
  const Vec3 p = a + d * *t;
  return GroundHit{p, normal(p), *t};
}

Vec3 DensityVoxels::normal(const Vec3& p) const {
  const double h = lattice_.geometry().voxelSize;
  const Vec3 g((densityAt(p + Vec3(h, 0, 0)) - densityAt(p - Vec3(h, 0, 0))),
               (densityAt(p + Vec3(0, h, 0)) - densityAt(p - Vec3(0, h, 0))),
               (densityAt(p + Vec3(0, 0, h)) - densityAt(p - Vec3(0, 0, h))));
  const double len = std::sqrt(glm::dot(g, g));
  if (!(len > 1e-9)) return Vec3(0.0, 0.0, 1.0);
  return -g / len;
}

double DensityVoxels::hardness(const Vec3& p) const {
  if (!hardness_) return 1.0;
  const VoxelLattice::Stencil s = lattice_.stencil(p);
  const float* rho = density_.data();
  const float* hard = hardness_->data();
  const std::size_t corners[8] = {s.base,        s.base + s.sx,        s.base + s.sy,        s.base + s.sy + s.sx,
                                  s.base + s.sz, s.base + s.sz + s.sx, s.base + s.sz + s.sy, s.base + s.sz + s.sy + s.sx};
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t c : corners) {
    if (rho[c] > 0.0f) best = std::min(best, double(hard[c]));
  }
  if (best < std::numeric_limits<double>::infinity()) return best;
  int i = 0, j = 0, k = 0;
  if (lattice_.voxelOf(p, i, j, k)) return (*hardness_)(i, j, k);
  return hard[s.base];
}

double DensityVoxels::removeFromBall(std::vector<VoxelWeight>& ball, double amount) {
  float* rho = density_.data();
  float* ero = erosion_.data();
  double removed = 0.0;
  auto take = [&](std::size_t idx, double want) {
    const float old = rho[idx];
    float now = static_cast<float>(std::max(0.0, double(old) - want));
    if (want >= double(old)) now = 0.0f;
    const double got = double(old) - double(now);
    rho[idx] = now;
    ero[idx] += static_cast<float>(got);
    removed += got;
    return got;
  };
  // Pass 1: eq. 5.15 (weights divided by hardness when there is a hardness grid).
  double sum = 0.0;
  for (VoxelWeight& v : ball) {
    if (hardness_) v.weight /= hardness_->values()[v.index];
    sum += v.weight;
  }
  double shortfall = 0.0;
  for (const VoxelWeight& v : ball) {
    const double want = amount * v.weight / sum;
    shortfall += want - take(v.index, want);
  }
  // Pass 2: the shortfall from the voxels that still hold matter, by weight * density.
  const double tiny = 1e-12 * amount;
  if (shortfall > tiny) {
    double s = 0.0;
    for (const VoxelWeight& v : ball) s += v.weight * rho[v.index];
    if (s > 0.0) {
      const double need = shortfall;
      for (const VoxelWeight& v : ball) {
        if (rho[v.index] > 0.0f) {
          const double want = need * v.weight * rho[v.index] / s;
          shortfall -= take(v.index, want);
        }
      }
    }
  }
  // Pass 3: what is still missing, by density (exact unless the ball runs out of matter).
  if (shortfall > tiny) {
    double s = 0.0;
    for (const VoxelWeight& v : ball) s += rho[v.index];
    if (s > 0.0) {
      const double f = std::min(1.0, shortfall / s);
      for (const VoxelWeight& v : ball) {
        if (rho[v.index] > 0.0f) take(v.index, f >= 1.0 ? double(rho[v.index]) : rho[v.index] * f);
      }
    }
  }
  return removed;
}

double DensityVoxels::applyChange(const Vec3& center, double radius, double volume) {
  validateChange(center, radius, volume);
  if (volume == 0.0) return 0.0;
  thread_local std::vector<VoxelWeight> ball;  // per thread: changes in disjoint tiles run concurrently
  if (!lattice_.ball(center, radius, ball)) return 0.0;
  const double vv = lattice_.voxelVolume();
  if (volume < 0.0) return -removeFromBall(ball, -volume / vv) * vv;

  double sum = 0.0;
  for (const VoxelWeight& v : ball) sum += v.weight;
  const Grid3Geometry& g = density_.geometry();
  const std::size_t layer = std::size_t(g.nx) * std::size_t(g.ny);
  float* rho = density_.data();
  float* dep = deposition_.data();
  double added = 0.0;
  for (const VoxelWeight& v : ball) {
    double amount = volume / vv * v.weight / sum;
    std::size_t idx = v.index;
    for (int k = v.k; k < g.nz && amount > 0.0; ++k, idx += layer) {
      const float old = rho[idx];
      const double room = 1.0 - double(old);
      if (room <= 0.0) continue;
      float now;
      if (amount >= room) {
        now = 1.0f;
        amount -= room;
      } else {
        now = std::min(1.0f, static_cast<float>(double(old) + amount));
        amount = 0.0;  // absorbed here (up to the float rounding of `now`)
      }
      const double got = double(now) - double(old);
      rho[idx] = now;
      dep[idx] += static_cast<float>(got);
      added += got;
    }
    // `amount` left over here went out of the top of the grid: not applied.
  }
  return added * vv;
}

double DensityVoxels::matterVolume() const {
  double sum = 0.0;
  for (float v : density_.values()) sum += v;
  return sum * lattice_.voxelVolume();
}

}  // namespace Atoll::terrain

namespace Atoll::terrain {

double DensityVoxels::matterNear(const Vec3& center, double radius, const Vec3& /*normal*/) const {
  return lattice_.sumInBall(density_.data(), center, radius) * lattice_.voxelVolume();
}

TerrainState DensityVoxels::state(const Grid3Geometry&) const {
  TerrainState s;
  s.density = density();
  s.voxelErosion = erosion();
  s.voxelDeposition = deposition();
  s.voxelMaterial = hardnessGrid();
  return s;
}

}  // namespace Atoll::terrain
