/// @file VoxelLattice.cpp
/// @brief Voxel index arithmetic, and the eq. 5.15 ball from cached stencils.
#include "atoll/terrain/VoxelLattice.h"

#include <array>
#include <atomic>
#include <cmath>
#include <mutex>

#include "atoll/core/Error.h"

namespace Atoll::terrain {
namespace {

bool sameGeometry(const Grid3Geometry& a, const Grid3Geometry& b) {
  return a.nx == b.nx && a.ny == b.ny && a.nz == b.nz && a.origin == b.origin && a.voxelSize == b.voxelSize;
}

constexpr int kSnap = 4;                         // the centre snaps to 1 / kSnap voxel
constexpr int kOffsets = kSnap * kSnap * kSnap;  // stencils per radius
constexpr int kCachedRadii = 8;                  // radii cached per lattice
constexpr double kMaxCachedVoxels = 60000.0;     // larger balls are built per call

}  // namespace

BallStencil makeBallStencil(double radiusVoxels, const Vec3& offset, const int* lo, const int* hi) {
  BallStencil s;
  const double r = radiusVoxels, r2 = r * r;
  const int reach = static_cast<int>(std::min(std::ceil(r) + 1.0, 1e9));
  int from[3], to[3];
  for (int axis = 0; axis < 3; ++axis) {
    from[axis] = lo ? std::max(-reach, lo[axis]) : -reach;
    to[axis] = hi ? std::min(reach, hi[axis]) : reach;
  }
  for (int dk = from[2]; dk <= to[2]; ++dk) {
    const double dz = dk - offset.z;
    for (int dj = from[1]; dj <= to[1]; ++dj) {
      const double dy = dj - offset.y, dyz = dy * dy + dz * dz;
      if (!(dyz < r2)) continue;
      int di0 = to[0] + 1, di1 = from[0] - 1;
      for (int di = from[0]; di <= to[0]; ++di) {
        const double dx = di - offset.x;
        if (dx * dx + dyz < r2) {
          di0 = std::min(di0, di);
          di1 = std::max(di1, di);
        }
      }
      if (di0 > di1) continue;
      BallStencil::Row row{dj, dk, di0, di1 - di0 + 1, s.weights.size(), 0.0, 0.0};
      for (int di = di0; di <= di1; ++di) {
        const double dx = di - offset.x;
        const double w = std::max(0.0, 1.0 - std::sqrt(dx * dx + dyz) / r);
        s.weights.push_back(w);
        row.sum += w;
        row.maxWeight = std::max(row.maxWeight, w);
      }
      s.weightSum += row.sum;
      s.rows.push_back(row);
      s.reach = std::max({s.reach, std::abs(dj), std::abs(dk), std::abs(di0), std::abs(di1)});
    }
  }
  return s;
}

/// The stencils of up to kCachedRadii radii, published lock-free once built.
class BallStencilCache {
 public:
  const BallStencil* find(double radiusVoxels, int offset) {
    for (const auto& slot : slots_) {
      const Entry* e = slot.load(std::memory_order_acquire);
      if (!e) break;
      if (e->radius == radiusVoxels) return &e->stencils[std::size_t(offset)];
    }
    if (4.19 * radiusVoxels * radiusVoxels * radiusVoxels > kMaxCachedVoxels) return nullptr;
    std::lock_guard<std::mutex> lock(mutex_);
    std::size_t n = 0;
    for (; n < slots_.size(); ++n) {
      const Entry* e = slots_[n].load(std::memory_order_acquire);
      if (!e) break;
      if (e->radius == radiusVoxels) return &e->stencils[std::size_t(offset)];
    }
    if (n == slots_.size()) return nullptr;
    auto entry = std::make_unique<Entry>();
    entry->radius = radiusVoxels;
    for (int q = 0; q < kOffsets; ++q) entry->stencils[std::size_t(q)] = makeBallStencil(radiusVoxels, offsetOf(q));
    owned_[n] = std::move(entry);
    slots_[n].store(owned_[n].get(), std::memory_order_release);
    return &owned_[n]->stencils[std::size_t(offset)];
  }

  static Vec3 offsetOf(int q) { return Vec3(q % kSnap, (q / kSnap) % kSnap, q / (kSnap * kSnap)) / double(kSnap); }

 private:
  struct Entry {
    double radius = 0.0;
    std::array<BallStencil, kOffsets> stencils;
  };
  std::array<std::atomic<const Entry*>, kCachedRadii> slots_{};
  std::array<std::unique_ptr<Entry>, kCachedRadii> owned_;
  std::mutex mutex_;
};

void validateVoxelGeometry(const Grid3Geometry& g, std::size_t valueCount, const std::string& field) {
  if (g.nx <= 0 || g.ny <= 0 || g.nz <= 0) {
    throw InputError(field, "the grid is empty (" + std::to_string(g.nx) + " x " + std::to_string(g.ny) + " x " +
                                std::to_string(g.nz) + " voxels)");
  }
  if (valueCount != g.count()) {
    throw InputError(field, "holds " + std::to_string(valueCount) + " values for " + std::to_string(g.count()) + " voxels");
  }
  if (!(std::isfinite(g.voxelSize) && g.voxelSize > 0.0)) {
    throw InputError(field + ".geometry.voxelSize", "voxel size must be positive and finite, got " + valueText(g.voxelSize));
  }
  if (!(std::isfinite(g.origin.x) && std::isfinite(g.origin.y) && std::isfinite(g.origin.z))) {
    throw InputError(field + ".geometry.origin", "origin must be finite, got (" + valueText(g.origin.x) + ", " +
                                                     valueText(g.origin.y) + ", " + valueText(g.origin.z) + ")");
  }
}

void validateVoxelHardness(const Grid3<float>& hardness, const Grid3Geometry& g, const std::string& field) {
  if (!sameGeometry(hardness.geometry(), g) || hardness.size() != g.count()) {
    throw InputError(field, "hardness grid must have the geometry of the terrain grid (" + std::to_string(g.nx) + " x " +
                                std::to_string(g.ny) + " x " + std::to_string(g.nz) + ")");
  }
  const Grid3Geometry& h = hardness.geometry();
  for (int k = 0; k < h.nz; ++k) {
    for (int j = 0; j < h.ny; ++j) {
      for (int i = 0; i < h.nx; ++i) {
        const float v = hardness(i, j, k);
        if (!(std::isfinite(v) && v > 0.0f)) {
          throw InputError(field, "hardness at " + indexText(i, j, k) + " is " + valueText(v) + ", not positive and finite");
        }
      }
    }
  }
}

VoxelLattice::VoxelLattice(const Grid3Geometry& g) : g_(g), balls_(std::make_shared<BallStencilCache>()) {
  inv_ = 1.0 / g.voxelSize;
  lo_ = g.origin - Vec3(0.5 * g.voxelSize);
  hi_ = lo_ + Vec3(g.nx, g.ny, g.nz) * g.voxelSize;
  lastX_ = g.nx - 1;
  lastY_ = g.ny - 1;
  lastZ_ = g.nz - 1;
  topX_ = std::max(g.nx - 2, 0);
  topY_ = std::max(g.ny - 2, 0);
  topZ_ = std::max(g.nz - 2, 0);
  sx_ = g.nx > 1 ? 1 : 0;
  sy_ = g.ny > 1 ? std::size_t(g.nx) : 0;
  sz_ = g.nz > 1 ? std::size_t(g.nx) * std::size_t(g.ny) : 0;
}

bool VoxelLattice::voxelOf(const Vec3& p, int& i, int& j, int& k) const {
  if (!(p.x >= lo_.x && p.y >= lo_.y && p.z >= lo_.z && p.x <= hi_.x && p.y <= hi_.y && p.z <= hi_.z)) return false;
  i = std::min(static_cast<int>((p.x - lo_.x) * inv_), g_.nx - 1);
  j = std::min(static_cast<int>((p.y - lo_.y) * inv_), g_.ny - 1);
  k = std::min(static_cast<int>((p.z - lo_.z) * inv_), g_.nz - 1);
  return true;
}

bool VoxelLattice::clip(const Vec3& a, const Vec3& d, double& t0, double& t1) const {
  for (int axis = 0; axis < 3; ++axis) {
    const double o = a[axis], v = d[axis];
    if (!(std::isfinite(o) && std::isfinite(v))) return false;
    if (v == 0.0) {
      if (o < lo_[axis] || o > hi_[axis]) return false;
      continue;
    }
    double ta = (lo_[axis] - o) / v, tb = (hi_[axis] - o) / v;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1;
}

VoxelBall VoxelLattice::ball(const Vec3& center, double radius) const {
  VoxelBall b;
  // The centre in voxel-centre coordinates, snapped to 1 / kSnap voxel (clamped far outside
  // the grid, where nothing is touched anyway).
  const Vec3 u = (center - g_.origin) * inv_;
  int base[3], q[3];
  for (int axis = 0; axis < 3; ++axis) {
    const double v = u[axis] >= -1e9 ? std::min(u[axis], 1e9) : -1e9;  // NaN too: never an int from NaN
    double whole = std::floor(v);
    double frac = std::nearbyint((v - whole) * kSnap);
    if (frac >= kSnap) {
      whole += 1.0;
      frac = 0.0;
    }
    base[axis] = static_cast<int>(whole);
    q[axis] = static_cast<int>(frac);
  }
  const int offset = q[0] + kSnap * (q[1] + kSnap * q[2]);
  const double rv = radius * inv_;
  const BallStencil* s = balls_ ? balls_->find(rv, offset) : nullptr;
  if (!s) {  // built for this call only, and only where the grid is (a huge radius stays cheap)
    thread_local BallStencil local;
    const int lo[3] = {-std::min(base[0], g_.nx), -std::min(base[1], g_.ny), -std::min(base[2], g_.nz)};
    const int hi[3] = {g_.nx - 1 - std::max(base[0], -1), g_.ny - 1 - std::max(base[1], -1), g_.nz - 1 - std::max(base[2], -1)};
    local = makeBallStencil(rv, BallStencilCache::offsetOf(offset), lo, hi);
    s = &local;
  }
  b.i = base[0];
  b.j = base[1];
  b.k = base[2];
  b.stencil = s;
  b.clipped = b.i - s->reach < 0 || b.i + s->reach >= g_.nx || b.j - s->reach < 0 || b.j + s->reach >= g_.ny ||
              b.k - s->reach < 0 || b.k + s->reach >= g_.nz;
  // Anything inside the grid? Surely when the base voxel is and the stencil holds it.
  const Vec3 f = BallStencilCache::offsetOf(offset);
  const bool holdsBase = f.x * f.x + (f.y * f.y + f.z * f.z) < rv * rv;
  const bool baseInside = b.i >= 0 && b.i < g_.nx && b.j >= 0 && b.j < g_.ny && b.k >= 0 && b.k < g_.nz;
  bool any = !s->rows.empty() && (!b.clipped || (baseInside && holdsBase));
  if (!any && b.clipped) forEachBallRow(b, [&](std::size_t, const double*, int, int, double) { any = true; });
  if (any) return b;
  b.stencil = nullptr;
  int i = 0, j = 0, k = 0;
  if (voxelOf(center, i, j, k)) {
    b.single = g_.index(i, j, k);
    b.singleK = k;
  }
  return b;
}

double VoxelLattice::ballWeightSum(const VoxelBall& b) const {
  if (!b.stencil) return b.single != VoxelBall::kNone ? 1.0 : 0.0;
  if (!b.clipped) return b.stencil->weightSum;
  // Row by row as the stencil's own sum: whole rows add their sums, clipped rows their part.
  double sum = 0.0;
  const double* weights = b.stencil->weights.data();
  for (const BallStencil::Row& r : b.stencil->rows) {
    const int j = b.j + r.dj, k = b.k + r.dk;
    if (j < 0 || j >= g_.ny || k < 0 || k >= g_.nz) continue;
    const int i0 = b.i + r.di0, i1 = i0 + r.n - 1;
    if (i0 >= 0 && i1 < g_.nx) {
      sum += r.sum;
      continue;
    }
    double part = 0.0;
    for (int i = std::max(i0, 0); i <= std::min(i1, g_.nx - 1); ++i) part += weights[r.first + std::size_t(i - i0)];
    sum += part;
  }
  return sum;
}

bool VoxelLattice::ball(const Vec3& center, double radius, std::vector<VoxelWeight>& out) const {
  out.clear();
  forEachBallRow(ball(center, radius), [&](std::size_t first, const double* w, int n, int k, double) {
    for (int m = 0; m < n; ++m) out.push_back({first + std::size_t(m), k, w[m]});
  });
  return !out.empty();
}

}  // namespace Atoll::terrain
