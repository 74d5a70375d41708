#include "atoll/island/RadialLayout.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "atoll/core/Error.h"

namespace Atoll::island {
namespace {

std::string ringField(int k) {
  return "island.rings[" + std::to_string(k) + "] ('" + std::string(kRingNames[static_cast<std::size_t>(k)]) + "')";
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

std::string fmtPoint(Vec2 p) { return "(" + fmt(p.x) + ", " + fmt(p.y) + ")"; }

// The closed polygon of a ring, without a duplicated closing point; validated.
std::vector<Vec2> closedPolygon(const RingStroke& ring, int k) {
  const std::string field = ringField(k);
  const std::string pointsField = "island.rings[" + std::to_string(k) + "].points";
  const std::string name(kRingNames[static_cast<std::size_t>(k)]);
  std::vector<Vec2> pts;
  for (std::size_t i = 0; i < ring.points.size(); ++i) {
    const Vec2 p = ring.points[i];
    if (!isFinite(p)) throw InputError(pointsField + "[" + std::to_string(i) + "]", "is not a finite point");
    if (pts.empty() || length2(p - pts.back()) > 1e-18) pts.push_back(p);
  }
  if (pts.size() < 3)
    throw InputError(pointsField, "ring '" + name + "' needs at least 3 distinct points, it has " + std::to_string(pts.size()));
  double perimeter = 0.0;
  std::vector<double> segs;
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    segs.push_back(length(pts[i + 1] - pts[i]));
    perimeter += segs.back();
  }
  const double gap = length(pts.back() - pts.front());
  if (!ring.closed) {
    std::nth_element(segs.begin(), segs.begin() + static_cast<long>(segs.size() / 2), segs.end());
    const double median = segs[segs.size() / 2];
    const double tolerance = std::max(3.0 * median, 0.03 * perimeter);
    if (gap > tolerance)
      throw InputError(field, "ring is open: its ends are " + fmt(gap) + " m apart (close the stroke or join its ends)");
  }
  if (gap <= 1e-9) pts.pop_back();
  if (pts.size() < 3) throw InputError(pointsField, "ring '" + name + "' needs at least 3 distinct points");
  return pts;
}

// Winding number of the polygon around p (non-zero: inside).
int winding(const std::vector<Vec2>& poly, Vec2 p) {
  int w = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec2 a = poly[i], b = poly[(i + 1) % poly.size()];
    const double side = cross(b - a, p - a);
    if (a.y <= p.y) {
      if (b.y > p.y && side > 0) ++w;
    } else if (b.y <= p.y && side < 0) {
      --w;
    }
  }
  return w;
}

// Farthest crossing of the ray centre + t * dir (t > 0) with the polygon, or -1.
double farthestCrossing(const std::vector<Vec2>& poly, Vec2 c, Vec2 dir) {
  double best = -1.0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec2 a = poly[i], b = poly[(i + 1) % poly.size()];
    const Vec2 e = b - a;
    const double denom = cross(dir, e);
    if (std::abs(denom) < 1e-300) continue;
    const Vec2 ac = a - c;
    const double t = cross(ac, e) / denom;
    const double s = cross(ac, dir) / denom;
    if (t > 0.0 && s >= -1e-9 && s <= 1.0 + 1e-9) best = std::max(best, t);
  }
  return best;
}

// Angle of (x, y) as a fraction of a full turn in [0, 1). Octant reduction and a minimax
// polynomial for atan on [0, 1] (|error| < 2e-6 rad, far below the 2048-sample angle table).
inline double turnFraction(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  const double hi = std::max(ax, ay), lo = std::min(ax, ay);
  if (hi == 0.0) return 0.0;
  const double t = lo / hi, t2 = t * t;
  double a =
      t * (0.99997726 + t2 * (-0.33262347 + t2 * (0.19354346 + t2 * (-0.11643287 + t2 * (0.05265332 + t2 * -0.01172120)))));
  if (ay > ax) a = 0.5 * std::numbers::pi - a;
  if (x < 0.0) a = std::numbers::pi - a;
  if (y < 0.0) a = 2.0 * std::numbers::pi - a;
  double f = a * (0.5 / std::numbers::pi);
  if (f >= 1.0) f -= 1.0;
  return f;
}

}  // namespace

double piecewiseDistance(double r, const double* radii, int n) {
  double inner = 0.0;
  for (int i = 0; i < n; ++i) {
    const double outer = radii[i];
    if (r < outer) return i + (r - inner) / (outer - inner);
    inner = outer;
  }
  const double width = n >= 2 ? radii[n - 1] - radii[n - 2] : radii[n - 1];
  return n + (r - radii[n - 1]) / width;
}

Vec2 RadialLayout::centroid(const std::vector<Vec2>& polygon) {
  double area2 = 0.0;
  Vec2 acc;
  const Vec2 o = polygon.front();
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Vec2 a = polygon[i] - o, b = polygon[(i + 1) % polygon.size()] - o;
    const double w = cross(a, b);
    area2 += w;
    acc += (a + b) * w;
  }
  if (std::abs(area2) < 1e-12) {
    Vec2 mean;
    for (const Vec2& p : polygon) mean += p;
    return mean * (1.0 / static_cast<double>(polygon.size()));
  }
  return o + acc * (1.0 / (3.0 * area2));
}

RadialLayout RadialLayout::fromRings(const std::array<RingStroke, kRingCount>& rings, Vec2 center) {
  if (!isFinite(center)) throw InputError("island.center", "is not a finite point");
  RadialLayout layout;
  layout.center_ = center;
  layout.table_.assign(static_cast<std::size_t>(kAngles) * kRingCount, 0.0);
  for (int k = 0; k < kRingCount; ++k) {
    const std::vector<Vec2> poly = closedPolygon(rings[static_cast<std::size_t>(k)], k);
    if (winding(poly, center) == 0)
      throw InputError(ringField(k),
                       "the island centre " + fmtPoint(center) + " is not inside this ring; every ring must surround the centre");
    // Radius along every sampled direction, in parallel (each direction is independent).
    std::vector<double> radius(kAngles);
    tbb::parallel_for(tbb::blocked_range<int>(0, kAngles, 64), [&](const tbb::blocked_range<int>& range) {
      for (int a = range.begin(); a != range.end(); ++a) {
        const double theta = 2.0 * std::numbers::pi * a / kAngles;
        radius[static_cast<std::size_t>(a)] = farthestCrossing(poly, center, {std::cos(theta), std::sin(theta)});
      }
    });
    double sum = 0.0, maxR = 0.0;
    for (int a = 0; a < kAngles; ++a) {
      const double theta = 2.0 * std::numbers::pi * a / kAngles;
      const Vec2 dir{std::cos(theta), std::sin(theta)};
      const double r = radius[static_cast<std::size_t>(a)];
      if (!(r > 0.0)) throw InputError(ringField(k), "the island centre " + fmtPoint(center) + " lies on the ring");
      if (k > 0) {
        const double inner = layout.table_[static_cast<std::size_t>(a) * kRingCount + static_cast<std::size_t>(k - 1)];
        if (r <= inner * (1.0 + 1e-9)) {
          const Vec2 where = center + dir * r;
          throw InputError(ringField(k), "ring crosses or lies inside ring '" +
                                             std::string(kRingNames[static_cast<std::size_t>(k - 1)]) + "' near " +
                                             fmtPoint(where) + "; each ring must enclose the previous one");
        }
      }
      layout.table_[static_cast<std::size_t>(a) * kRingCount + static_cast<std::size_t>(k)] = r;
      sum += r;
      maxR = std::max(maxR, r);
    }
    layout.meanRadius_[static_cast<std::size_t>(k)] = sum / kAngles;
    layout.maxRadius_[static_cast<std::size_t>(k)] = maxR;
  }
  return layout;
}

double RadialLayout::radius(int ring, double theta) const {
  double u = theta / (2.0 * std::numbers::pi) * kAngles;
  u -= std::floor(u / kAngles) * kAngles;
  const int a0 = std::min(static_cast<int>(u), kAngles - 1);
  const int a1 = (a0 + 1) % kAngles;
  const double f = u - a0;
  const double r0 = table_[static_cast<std::size_t>(a0) * kRingCount + static_cast<std::size_t>(ring)];
  const double r1 = table_[static_cast<std::size_t>(a1) * kRingCount + static_cast<std::size_t>(ring)];
  return r0 + f * (r1 - r0);
}

double RadialLayout::xtilde(Vec2 p) const {
  const Vec2 d = p - center_;
  const double r = length(d);
  const double u = turnFraction(d.y, d.x) * kAngles;
  const int a0 = std::min(static_cast<int>(u), kAngles - 1);
  const int a1 = a0 + 1 == kAngles ? 0 : a0 + 1;
  const double f = u - a0;
  const double* t0 = &table_[static_cast<std::size_t>(a0) * kRingCount];
  const double* t1 = &table_[static_cast<std::size_t>(a1) * kRingCount];
  double radii[kRingCount];
  for (int k = 0; k < kRingCount; ++k) radii[k] = t0[k] + f * (t1[k] - t0[k]);
  return piecewiseDistance(r, radii, kRingCount);
}

}  // namespace Atoll::island
