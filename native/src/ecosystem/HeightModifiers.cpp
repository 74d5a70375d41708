/// @file HeightModifiers.cpp
/// @brief Coarse height functions of the environmental objects and their combination with the
/// terrain's height (thesis §3.5.2, eq. 3.9).
#include "atoll/ecosystem/HeightModifiers.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>

#include "atoll/core/Error.h"

namespace Atoll::ecosystem {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void checkObject(const CoarseHeight& o, const std::string& prefix) {
  if (!std::isfinite(o.amplitude)) throw InputError(prefix + "amplitude", "must be finite, got " + valueText(o.amplitude));
  if (o.shape != CoarseShape::None && (!std::isfinite(o.radius) || !(o.radius > 0.0)))
    throw InputError(prefix + "radius", "must be finite and > 0, got " + valueText(o.radius));
}

void checkSkeleton(const Skeleton* s, const std::string& field) {
  if (s == nullptr) throw InputError(field, "is null");
  if (!isWellFormed(*s))
    throw InputError(field, "is not well formed (finite points, enough for its kind, no repeated consecutive point)");
}

/// H_o⁺ from the profile f (> 0), the input height and the water level.
double objectHeight(const CoarseHeight& o, double f, double baseHeight, double waterLevel) {
  switch (o.category) {
    case HeightCategory::Ground:
      return baseHeight + f * (o.amplitude - baseHeight);
    case HeightCategory::Altitude:
      return baseHeight + f * (waterLevel - o.amplitude - baseHeight);
    case HeightCategory::Surface:
      break;
  }
  return o.amplitude * f;
}

struct Segment {
  Vec2 a, ab;
  double l2 = 0.0;
};

/// An object prepared for the grid: its segments and the samples it can reach.
struct Reach {
  const Skeleton* skeleton = nullptr;
  CoarseHeight height;
  std::vector<Segment> segments;
  int i0 = 0, i1 = -1, j0 = 0, j1 = -1;
};

}  // namespace

double shapeProfile(CoarseShape shape, double d, double r) {
  if (shape == CoarseShape::None || !(d < r)) return 0.0;
  const double t = d / r;
  switch (shape) {
    case CoarseShape::Cone:
      return 1.0 - t;
    case CoarseShape::Dome:
    case CoarseShape::Cylinder:
      return std::sqrt(1.0 - t * t);
    case CoarseShape::Plateau:
      return 1.0 - t * t * (3.0 - 2.0 * t);
    case CoarseShape::None:
      break;
  }
  return 0.0;
}

double coarseHeight(const CoarseHeight& object, const Skeleton& skeleton, Vec2 p, double waterLevel, double baseHeight,
                    bool* covers) {
  checkObject(object, "");
  checkSkeleton(&skeleton, "skeleton");
  if (!std::isfinite(waterLevel)) throw InputError("waterLevel", "must be finite, got " + valueText(waterLevel));
  if (!std::isfinite(baseHeight)) throw InputError("baseHeight", "must be finite, got " + valueText(baseHeight));
  const double d = contains(skeleton, p) ? 0.0 : closestPoint(skeleton, p).distance;
  const double f = shapeProfile(object.shape, d, object.radius);
  if (covers != nullptr) *covers = f > 0.0;
  if (!(f > 0.0)) return object.category == HeightCategory::Surface ? 0.0 : baseHeight;
  return objectHeight(object, f, baseHeight, waterLevel);
}

Grid<float> modifiedHeights(const Grid<float>& baseHeights, double waterLevel,
                            const std::vector<std::pair<const Skeleton*, CoarseHeight>>& objects) {
  const GridGeometry& g = baseHeights.geometry();
  if (g.nx < 1) throw InputError("baseHeights.nx", "must be at least 1, got " + std::to_string(g.nx));
  if (g.ny < 1) throw InputError("baseHeights.ny", "must be at least 1, got " + std::to_string(g.ny));
  if (!isFinite(g.cellSize) || !(g.cellSize.x > 0.0) || !(g.cellSize.y > 0.0))
    throw InputError("baseHeights.cellSize",
                     "must be finite and > 0, got (" + valueText(g.cellSize.x) + ", " + valueText(g.cellSize.y) + ")");
  if (!isFinite(g.origin)) throw InputError("baseHeights.origin", "must be finite");
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      if (!std::isfinite(baseHeights(i, j)))
        throw InputError("baseHeights(" + std::to_string(i) + ", " + std::to_string(j) + ")",
                         "must be finite, got " + valueText(baseHeights(i, j)));
    }
  }
  if (!std::isfinite(waterLevel)) throw InputError("waterLevel", "must be finite, got " + valueText(waterLevel));

  std::vector<Reach> reaches;
  reaches.reserve(objects.size());
  for (std::size_t k = 0; k < objects.size(); ++k) {
    const std::string prefix = "objects[" + std::to_string(k) + "].";
    checkSkeleton(objects[k].first, prefix + "skeleton");
    checkObject(objects[k].second, prefix);
    if (objects[k].second.shape == CoarseShape::None) continue;
    Reach r;
    r.skeleton = objects[k].first;
    r.height = objects[k].second;
    const Skeleton& s = *r.skeleton;
    const std::size_t n = s.points.size();
    const std::size_t count = s.kind == SkeletonKind::Point ? 1 : s.kind == SkeletonKind::Region ? n : n - 1;
    Vec2 lo{kInf, kInf}, hi{-kInf, -kInf};
    for (std::size_t m = 0; m < count; ++m) {
      const Vec2 a = s.points[m], ab = s.kind == SkeletonKind::Point ? Vec2{} : s.points[(m + 1) % n] - a;
      r.segments.push_back({a, ab, length2(ab)});
    }
    for (const Vec2& v : s.points) {
      lo = {std::min(lo.x, v.x), std::min(lo.y, v.y)};
      hi = {std::max(hi.x, v.x), std::max(hi.y, v.y)};
    }
    const double reach = r.height.radius;
    r.i0 = static_cast<int>(std::clamp(std::ceil((lo.x - reach - g.origin.x) / g.cellSize.x), 0.0, double(g.nx)));
    r.i1 = static_cast<int>(std::clamp(std::floor((hi.x + reach - g.origin.x) / g.cellSize.x), -1.0, double(g.nx - 1)));
    r.j0 = static_cast<int>(std::clamp(std::ceil((lo.y - reach - g.origin.y) / g.cellSize.y), 0.0, double(g.ny)));
    r.j1 = static_cast<int>(std::clamp(std::floor((hi.y + reach - g.origin.y) / g.cellSize.y), -1.0, double(g.ny - 1)));
    if (r.i0 <= r.i1 && r.j0 <= r.j1) reaches.push_back(std::move(r));
  }

  Grid<float> out(g);
  tbb::parallel_for(tbb::blocked_range<int>(0, g.ny), [&](const tbb::blocked_range<int>& rows) {
    std::vector<double> groundMax(g.nx), altitudeMin(g.nx), surfaceSum(g.nx), xs;
    std::vector<char> inside(g.nx);
    for (int j = rows.begin(); j < rows.end(); ++j) {
      std::fill(groundMax.begin(), groundMax.end(), -kInf);
      std::fill(altitudeMin.begin(), altitudeMin.end(), kInf);
      std::fill(surfaceSum.begin(), surfaceSum.end(), 0.0);
      const double y = g.position(0, j).y;
      for (const Reach& r : reaches) {
        if (j < r.j0 || j > r.j1) continue;
        const bool region = r.skeleton->kind == SkeletonKind::Region;
        if (region) {
          // Even-odd crossings of this row, with the arithmetic of contains().
          xs.clear();
          const auto& pts = r.skeleton->points;
          for (std::size_t k = 0, prev = pts.size() - 1; k < pts.size(); prev = k++) {
            const Vec2 a = pts[k], b = pts[prev];
            if ((a.y > y) != (b.y > y)) xs.push_back((b.x - a.x) * (y - a.y) / (b.y - a.y) + a.x);
          }
          std::sort(xs.begin(), xs.end());
          std::size_t beyond = 0;
          for (int i = r.i0; i <= r.i1; ++i) {
            const double x = g.position(i, j).x;
            while (beyond < xs.size() && !(x < xs[beyond])) ++beyond;
            inside[i] = (xs.size() - beyond) % 2 == 1;
          }
        }
        for (int i = r.i0; i <= r.i1; ++i) {
          const Vec2 p = g.position(i, j);
          double d = 0.0;
          if (!(region && inside[i])) {
            double best = kInf;
            for (const Segment& s : r.segments) {
              const double t = s.l2 > 0.0 ? std::clamp(dot(p - s.a, s.ab) / s.l2, 0.0, 1.0) : 0.0;
              best = std::min(best, length2(p - (s.a + s.ab * t)));
            }
            d = std::sqrt(best);
          }
          const double f = shapeProfile(r.height.shape, d, r.height.radius);
          if (!(f > 0.0)) continue;
          const double h = objectHeight(r.height, f, baseHeights(i, j), waterLevel);
          switch (r.height.category) {
            case HeightCategory::Ground:
              groundMax[i] = std::max(groundMax[i], h);
              break;
            case HeightCategory::Altitude:
              altitudeMin[i] = std::min(altitudeMin[i], h);
              break;
            case HeightCategory::Surface:
              surfaceSum[i] += h;
              break;
          }
        }
      }
      for (int i = 0; i < g.nx; ++i) {
        const bool ground = groundMax[i] > -kInf, altitude = altitudeMin[i] < kInf;
        double h = baseHeights(i, j);
        if (ground && altitude) {
          h = std::max(groundMax[i], altitudeMin[i]);
        } else if (ground) {
          h = groundMax[i];
        } else if (altitude) {
          h = altitudeMin[i];
        }
        out(i, j) = static_cast<float>(h + surfaceSum[i]);
      }
    }
  });
  return out;
}

}  // namespace Atoll::ecosystem
