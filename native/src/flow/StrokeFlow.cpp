#include "atoll/flow/StrokeFlow.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "FlowGrid.h"
#include "atoll/core/CatmullRom.h"
#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"

namespace Atoll::flow {
namespace {

using detail::finite;
using detail::str;
using detail::trilinear;

constexpr double kCutoffSigmas = 4.5;  // exp(-4.5^2 / 2) ~ 4e-5: zero beyond

struct Closest {
  double d2 = std::numeric_limits<double>::infinity();
  Vec3 tangent{0.0};
};

// Closest point to q (scaled space) on segment k of a curve whose points are in scaled space.
inline void closestOnSegment(const std::vector<Vec3>& pts, const std::vector<Vec3>& tangents, std::size_t k, const Vec3& q,
                             Closest& best) {
  const Vec3 a = pts[k], e = pts[k + 1] - a;
  const double len2 = glm::dot(e, e);
  const double t = len2 > 0.0 ? std::clamp(glm::dot(q - a, e) / len2, 0.0, 1.0) : 0.0;
  const Vec3 d = q - (a + e * t);
  const double d2 = glm::dot(d, d);
  if (d2 < best.d2) {
    best.d2 = d2;
    const Vec3 tg = tangents[k] * (1.0 - t) + tangents[k + 1] * t;
    const double n = glm::length(tg);
    best.tangent = n > 0.0 ? tg / n : tangents[k];
  }
}

}  // namespace

FlowStroke planarStroke(const std::vector<Vec2>& points, double height, double speed, double sigma, double verticalSigma) {
  FlowStroke s;
  s.points.reserve(points.size());
  for (const Vec2& p : points) s.points.emplace_back(p.x, p.y, height);
  s.speed = speed;
  s.sigma = sigma;
  s.verticalSigma = verticalSigma;
  return s;
}

namespace {

// The box to rasterise over and the spacing asked for: finite, not empty, spacing >= 0.
void checkRegion(const Box3& region, double rasterSpacing) {
  if (!finite(region.min) || !finite(region.max)) throw InputError("region", "must be finite");
  if (!(region.min.x < region.max.x && region.min.y < region.max.y && region.min.z < region.max.z))
    throw InputError("region", "min must be below max on every axis");
  if (!(rasterSpacing >= 0.0) || !std::isfinite(rasterSpacing))
    throw InputError("rasterSpacing", "must be >= 0 and finite (0: automatic), got " + str(rasterSpacing));
}

// sigma_z: the vertical width of a stroke's falloff (its sigma where none is given) [m].
double verticalWidth(const FlowStroke& stroke) { return stroke.verticalSigma > 0.0 ? stroke.verticalSigma : stroke.sigma; }

// Raster spacings h (horizontal) and hz (vertical) over a region of `size` [m]: the spacing asked
// for, or a sixth of the narrowest sigma and sigma_z, both coarsened until the raster has at most
// 2^21 nodes.
void rasterSpacings(const Vec3& size, double narrowest, double thinnest, double rasterSpacing, double& h, double& hz) {
  auto nodes = [&](double h, double hz) {
    return (std::ceil(size.x / h) + 1.0) * (std::ceil(size.y / h) + 1.0) * (std::ceil(size.z / hz) + 1.0);
  };
  h = rasterSpacing;
  hz = rasterSpacing;
  if (h == 0.0) {
    h = narrowest / 6.0;
    hz = thinnest / 6.0;
    while (nodes(h, hz) > double(1 << 21)) {
      h *= 1.2599210498948732;  // 2^(1/3) on both: halves the node count
      hz *= 1.2599210498948732;
    }
  } else if (nodes(h, hz) > double(1 << 24)) {
    throw InputError("rasterSpacing", "gives more than 2^24 raster nodes over the region, got " + str(h));
  }
}

}  // namespace

StrokeFlow::StrokeFlow(const std::vector<FlowStroke>& strokes, const Box3& region, double rasterSpacing) : region_(region) {
  checkRegion(region, rasterSpacing);
  double narrowest = std::numeric_limits<double>::infinity(), thinnest = narrowest;
  for (std::size_t s = 0; s < strokes.size(); ++s) {
    curves_.push_back(splineStroke(strokes[s], "strokes[" + std::to_string(s) + "]"));
    narrowest = std::min(narrowest, strokes[s].sigma);
    thinnest = std::min(thinnest, verticalWidth(strokes[s]));
  }
  if (curves_.empty()) return;

  const Vec3 size = region.size();
  double h, hz;
  rasterSpacings(size, narrowest, thinnest, rasterSpacing, h, hz);
  spacing_ = h;
  verticalSpacing_ = hz;
  Grid3Geometry g;
  g.nx = static_cast<int>(std::ceil(size.x / h)) + 1;
  g.ny = static_cast<int>(std::ceil(size.y / h)) + 1;
  g.nz = static_cast<int>(std::ceil(size.z / hz)) + 1;
  g.origin = region.min;
  g.voxelSize = h;  // horizontal; node (i, j, k) is at origin + (i h, j h, k hz)
  raster_ = Grid3<Vec3>(g, Vec3(0.0));
  rasterise();
}

StrokeFlow::Curve StrokeFlow::splineStroke(const FlowStroke& stroke, const std::string& field) {
  if (!std::isfinite(stroke.speed)) throw InputError(field + ".speed", "must be finite, got " + str(stroke.speed));
  if (!(stroke.sigma > 0.0) || !std::isfinite(stroke.sigma))
    throw InputError(field + ".width", "must be positive and finite, got " + str(stroke.sigma));
  if (!(stroke.verticalSigma >= 0.0) || !std::isfinite(stroke.verticalSigma))
    throw InputError(field + ".vertical_width", "must be >= 0 and finite (0: sigma), got " + str(stroke.verticalSigma));
  const double sigmaZ = verticalWidth(stroke);
  const double zScale = stroke.sigma / sigmaZ;
  // The curve lives in the scaled space (z * sigma / sigma_z) where the falloff is isotropic.
  std::vector<Vec3> pts;
  for (const Vec3& p : stroke.points) {
    if (!finite(p)) throw InputError(field + ".points", "contains a non-finite point");
    const Vec3 q(p.x, p.y, p.z * zScale);
    if (pts.empty() || glm::length(q - pts.back()) > 1e-9) pts.push_back(q);
  }
  if (pts.size() < 2) throw InputError(field + ".points", "needs at least two distinct points");
  Curve c;
  CurveSamples<Vec3> samples = sampleCentripetalCatmullRom(pts, 0.25 * stroke.sigma);
  c.points = std::move(samples.points);
  c.tangents = std::move(samples.tangents);
  for (Vec3& t : c.tangents) t = glm::normalize(Vec3(t.x, t.y, t.z / zScale));  // back to world directions
  c.speed = stroke.speed;
  c.sigma = stroke.sigma;
  c.zScale = zScale;
  return c;
}

void StrokeFlow::rasterise() {
  const Grid3Geometry& g = raster_.geometry();
  const double h = spacing_, hz = verticalSpacing_;
  tbb::parallel_for(tbb::blocked_range<int>(0, g.nz), [&](const tbb::blocked_range<int>& slabs) {
    // Closest point per node of the slab for the current curve; `stamp` tells which nodes the
    // current (slab, curve) pass has touched, so nothing is cleared or read beyond them.
    const std::size_t slabSize = static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny);
    std::vector<Closest> best(slabSize);
    std::vector<std::int64_t> stamp(slabSize, -1);
    std::int64_t pass = 0;
    for (int k = slabs.begin(); k != slabs.end(); ++k) {
      const double z = g.origin.z + k * hz;
      Vec3* slab = raster_.data() + static_cast<std::size_t>(k) * slabSize;
      for (const Curve& c : curves_) {
        ++pass;
        const double cutoff = kCutoffSigmas * c.sigma;
        const double zs = z * c.zScale;
        int iMin = g.nx, iMax = -1, jMin = g.ny, jMax = -1;
        for (std::size_t s = 0; s + 1 < c.points.size(); ++s) {
          const Vec3 a = c.points[s], b = c.points[s + 1];
          const double dz = std::max({std::min(a.z, b.z) - zs, zs - std::max(a.z, b.z), 0.0});
          if (dz > cutoff) continue;
          const double reach = std::sqrt(cutoff * cutoff - dz * dz);  // horizontal reach at this slab
          const auto first = [&](double v, double o, int n) { return limits::clampedFloor((v - o) / h, 0, n - 1); };
          const auto last = [&](double v, double o, int n) { return limits::clampedCeil((v - o) / h, 0, n - 1); };
          const int i0 = first(std::min(a.x, b.x) - reach, g.origin.x, g.nx),
                    i1 = last(std::max(a.x, b.x) + reach, g.origin.x, g.nx);
          const int j0 = first(std::min(a.y, b.y) - reach, g.origin.y, g.ny),
                    j1 = last(std::max(a.y, b.y) + reach, g.origin.y, g.ny);
          iMin = std::min(iMin, i0);
          iMax = std::max(iMax, i1);
          jMin = std::min(jMin, j0);
          jMax = std::max(jMax, j1);
          for (int j = j0; j <= j1; ++j)
            for (int i = i0; i <= i1; ++i) {
              const std::size_t n = static_cast<std::size_t>(j) * g.nx + i;
              if (stamp[n] != pass) {
                stamp[n] = pass;
                best[n] = Closest{};
              }
              closestOnSegment(c.points, c.tangents, s, Vec3(g.origin.x + i * h, g.origin.y + j * h, zs), best[n]);
            }
        }
        const double inv2s2 = 1.0 / (2.0 * c.sigma * c.sigma);
        for (int j = jMin; j <= jMax; ++j)
          for (int i = iMin; i <= iMax; ++i) {
            const std::size_t n = static_cast<std::size_t>(j) * g.nx + i;
            if (stamp[n] == pass && best[n].d2 <= cutoff * cutoff)
              slab[n] += best[n].tangent * (c.speed * std::exp(-best[n].d2 * inv2s2));
          }
      }
    }
  });
}

Vec3 StrokeFlow::exactVelocity(const Vec3& p) const {
  Vec3 sum(0.0);
  for (const Curve& c : curves_) {
    Closest best;
    const Vec3 q(p.x, p.y, p.z * c.zScale);
    for (std::size_t s = 0; s + 1 < c.points.size(); ++s) closestOnSegment(c.points, c.tangents, s, q, best);
    const double cutoff = kCutoffSigmas * c.sigma;
    if (best.d2 <= cutoff * cutoff) sum += best.tangent * (c.speed * std::exp(-best.d2 / (2.0 * c.sigma * c.sigma)));
  }
  return sum;
}

Vec3 StrokeFlow::velocity(const Vec3& p) const {
  if (curves_.empty()) return Vec3(0.0);
  if (!region_.contains(p)) return exactVelocity(p);
  const Vec3& o = raster_.geometry().origin;
  return trilinear(raster_, (p.x - o.x) / spacing_, (p.y - o.y) / spacing_, (p.z - o.z) / verticalSpacing_);
}

}  // namespace Atoll::flow
