#include "atoll/island/WindField.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "atoll/core/Limits.h"

namespace Atoll::island {
namespace {

constexpr double kCutoffSigmas = 4.5;  // exp(-4.5^2 / 2) ~ 4e-5: the field is zero beyond

struct Closest {
  double d2 = std::numeric_limits<double>::infinity();
  Vec2 tangent;
};

// Closest point of segment k of the curve to p, with the tangent interpolated along it.
inline void closestOnSegment(const SampledCurve& c, std::size_t k, Vec2 p, Closest& best) {
  const Vec2 a = c.points[k], b = c.points[k + 1];
  const Vec2 e = b - a;
  const double len2 = length2(e);
  const double t = len2 > 0.0 ? std::clamp(dot(p - a, e) / len2, 0.0, 1.0) : 0.0;
  const Vec2 q = a + e * t;
  const double d2 = length2(p - q);
  if (d2 < best.d2) {
    best.d2 = d2;
    const Vec2 tg = c.tangents[k] * (1.0 - t) + c.tangents[k + 1] * t;
    const double n = length(tg);
    best.tangent = n > 0.0 ? tg * (1.0 / n) : c.tangents[k];
  }
}

}  // namespace

WindField::WindField(const std::vector<WindStroke>& strokes, const GridGeometry& extent) {
  double minSigma = std::numeric_limits<double>::infinity();
  double reach = 0.0;
  for (const WindStroke& s : strokes) {
    Curve c{sampleCatmullRom(s.points, s.width * 0.25, "island.wind[" + std::to_string(curves_.size()) + "]"), s.width,
            s.strength};
    curves_.push_back(std::move(c));
    minSigma = std::min(minSigma, s.width);
    reach += std::abs(s.strength);
  }
  if (curves_.empty()) return;

  // Raster covering the output grid plus the farthest a warped point can travel.
  const Vec2 lo = extent.origin - Vec2{reach, reach};
  const Vec2 hi = extent.position(extent.nx - 1, extent.ny - 1) + Vec2{reach, reach};
  const double wantSpacing = minSigma / 6.0;
  auto samples = [&](double span, int outputSamples) {
    return limits::clampedCeil(span / wantSpacing + 1.0, 2, std::max(2, outputSamples + 1));
  };
  GridGeometry g;
  g.nx = samples(hi.x - lo.x, extent.nx);
  g.ny = samples(hi.y - lo.y, extent.ny);
  g.origin = lo;
  g.cellSize = {(hi.x - lo.x) / (g.nx - 1), (hi.y - lo.y) / (g.ny - 1)};
  raster_ = Grid<Vec2>(g);

  tbb::parallel_for(tbb::blocked_range<int>(0, g.ny), [&](const tbb::blocked_range<int>& rows) {
    std::vector<Closest> best(static_cast<std::size_t>(g.nx));
    for (int j = rows.begin(); j != rows.end(); ++j) {
      const double y = g.origin.y + j * g.cellSize.y;
      for (const Curve& c : curves_) {
        const double cutoff = kCutoffSigmas * c.sigma;
        std::fill(best.begin(), best.end(), Closest{});
        for (std::size_t k = 0; k + 1 < c.samples.points.size(); ++k) {
          const Vec2 a = c.samples.points[k], b = c.samples.points[k + 1];
          if (y < std::min(a.y, b.y) - cutoff || y > std::max(a.y, b.y) + cutoff) continue;
          const double x0 = std::min(a.x, b.x) - cutoff, x1 = std::max(a.x, b.x) + cutoff;
          const int i0 = limits::clampedFloor((x0 - g.origin.x) / g.cellSize.x, 0, g.nx - 1);
          const int i1 = limits::clampedCeil((x1 - g.origin.x) / g.cellSize.x, 0, g.nx - 1);
          for (int i = i0; i <= i1; ++i)
            closestOnSegment(c.samples, k, {g.origin.x + i * g.cellSize.x, y}, best[static_cast<std::size_t>(i)]);
        }
        const double inv2s2 = 1.0 / (2.0 * c.sigma * c.sigma);
        for (int i = 0; i < g.nx; ++i) {
          const Closest& b = best[static_cast<std::size_t>(i)];
          if (b.d2 <= cutoff * cutoff) raster_(i, j) += b.tangent * (c.strength * std::exp(-b.d2 * inv2s2));
        }
      }
    }
  });
}

void WindField::scale(const std::function<double(Vec2)>& factor) {
  if (curves_.empty()) return;
  const GridGeometry& g = raster_.geometry();
  tbb::parallel_for(tbb::blocked_range<int>(0, g.ny), [&](const tbb::blocked_range<int>& rows) {
    for (int j = rows.begin(); j != rows.end(); ++j)
      for (int i = 0; i < g.nx; ++i) raster_(i, j) = raster_(i, j) * factor(g.position(i, j));
  });
}

Vec2 WindField::displacement(Vec2 p) const {
  if (curves_.empty()) return {};
  const GridGeometry& g = raster_.geometry();
  const double u = std::clamp((p.x - g.origin.x) / g.cellSize.x, 0.0, g.nx - 1.0);
  const double v = std::clamp((p.y - g.origin.y) / g.cellSize.y, 0.0, g.ny - 1.0);
  const int i0 = limits::clampedFloor(u, 0, g.nx - 2);
  const int j0 = limits::clampedFloor(v, 0, g.ny - 2);
  const double fu = u - i0, fv = v - j0;
  const Vec2 a = raster_(i0, j0) * (1 - fu) + raster_(i0 + 1, j0) * fu;
  const Vec2 b = raster_(i0, j0 + 1) * (1 - fu) + raster_(i0 + 1, j0 + 1) * fu;
  return a * (1 - fv) + b * fv;
}

Vec2 WindField::exactDisplacement(Vec2 p) const {
  Vec2 sum;
  for (const Curve& c : curves_) {
    Closest best;
    for (std::size_t k = 0; k + 1 < c.samples.points.size(); ++k) closestOnSegment(c.samples, k, p, best);
    sum += best.tangent * (c.strength * std::exp(-best.d2 / (2.0 * c.sigma * c.sigma)));
  }
  return sum;
}

}  // namespace Atoll::island
