/// @file Skeleton.cpp
/// @brief Plane geometry of skeletons: closest points, inside tests, lengths, areas, crossings.
#include "atoll/ecosystem/Skeleton.h"

#include <algorithm>
#include <cmath>

namespace Atoll::ecosystem {
namespace {

std::size_t segmentCount(const Skeleton& s) {
  const std::size_t n = s.points.size();
  if (s.kind == SkeletonKind::Point || n < 2) return 0;
  return s.kind == SkeletonKind::Region ? n : n - 1;
}

Vec2 endOf(const Skeleton& s, std::size_t k) { return s.points[(k + 1) % s.points.size()]; }

// Orientation of c against the line a -> b: > 0 left, < 0 right, 0 on it.
double orient(Vec2 a, Vec2 b, Vec2 c) { return cross(b - a, c - a); }

bool onSegment(Vec2 a, Vec2 b, Vec2 c) {  // c collinear with a, b: within their box?
  return std::min(a.x, b.x) <= c.x && c.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= c.y && c.y <= std::max(a.y, b.y);
}

bool segmentsMeet(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  const double o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
  if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) return true;
  return (o1 == 0 && onSegment(a, b, c)) || (o2 == 0 && onSegment(a, b, d)) || (o3 == 0 && onSegment(c, d, a)) ||
         (o4 == 0 && onSegment(c, d, b));
}

}  // namespace

ClosestPoint closestPoint(const Skeleton& s, Vec2 p) {
  ClosestPoint best;
  if (s.points.empty()) return best;
  if (s.kind == SkeletonKind::Point || s.points.size() == 1) {
    best.point = s.points.front();
    best.distance = Atoll::length(p - best.point);
    return best;
  }
  double bestD2 = INFINITY;
  for (std::size_t k = 0; k < segmentCount(s); ++k) {
    const Vec2 a = s.points[k], b = endOf(s, k), ab = b - a;
    const double l2 = length2(ab);
    const double t = l2 > 0.0 ? std::clamp(dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
    const Vec2 q = a + ab * t;
    const double d2 = length2(p - q);
    if (d2 < bestD2) {
      bestD2 = d2;
      best.point = q;
      best.segment = static_cast<int>(k);
      best.tangent = l2 > 0.0 ? ab * (1.0 / std::sqrt(l2)) : Vec2{};
    }
  }
  best.distance = std::sqrt(bestD2);
  return best;
}

bool contains(const Skeleton& s, Vec2 p) {
  if (s.kind != SkeletonKind::Region || s.points.size() < 3) return false;
  bool inside = false;
  const std::size_t n = s.points.size();
  for (std::size_t k = 0, prev = n - 1; k < n; prev = k++) {
    const Vec2 a = s.points[k], b = s.points[prev];
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) inside = !inside;
  }
  return inside;
}

double length(const Skeleton& s) {
  double total = 0.0;
  for (std::size_t k = 0; k < segmentCount(s); ++k) total += Atoll::length(endOf(s, k) - s.points[k]);
  return total;
}

double signedArea(const std::vector<Vec2>& polygon) {
  double twice = 0.0;
  const std::size_t n = polygon.size();
  for (std::size_t k = 0; k < n; ++k) twice += cross(polygon[k], polygon[(k + 1) % n]);
  return 0.5 * twice;
}

double area(const Skeleton& s) { return s.kind == SkeletonKind::Region ? std::abs(signedArea(s.points)) : 0.0; }

bool selfIntersects(const Skeleton& s) {
  const std::size_t m = segmentCount(s);
  const bool closed = s.kind == SkeletonKind::Region;
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = i + 2; j < m; ++j) {
      if (closed && i == 0 && j == m - 1) continue;  // adjacent through the closing point
      if (segmentsMeet(s.points[i], endOf(s, i), s.points[j], endOf(s, j))) return true;
    }
  }
  return false;
}

bool isWellFormed(const Skeleton& s) {
  const std::size_t need = s.kind == SkeletonKind::Point ? 1 : s.kind == SkeletonKind::Curve ? 2 : 3;
  if (s.points.size() < need || (s.kind == SkeletonKind::Point && s.points.size() != 1)) return false;
  for (const Vec2& v : s.points) {
    if (!isFinite(v)) return false;
  }
  for (std::size_t k = 0; k < segmentCount(s); ++k) {
    if (s.points[k] == endOf(s, k)) return false;
  }
  return true;
}

Vec2 centre(const Skeleton& s) {
  if (s.points.empty()) return {};
  if (s.kind == SkeletonKind::Point) return s.points.front();
  if (s.kind == SkeletonKind::Curve) {
    const double half = 0.5 * length(s);
    double run = 0.0;
    for (std::size_t k = 0; k + 1 < s.points.size(); ++k) {
      const Vec2 a = s.points[k], b = s.points[k + 1];
      const double l = Atoll::length(b - a);
      if (run + l >= half && l > 0.0) return a + (b - a) * ((half - run) / l);
      run += l;
    }
    return s.points.back();
  }
  const double a = signedArea(s.points);
  if (a == 0.0) return s.points.front();
  Vec2 c;
  const std::size_t n = s.points.size();
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2 p = s.points[k], q = s.points[(k + 1) % n];
    const double w = cross(p, q);
    c += (p + q) * w;
  }
  return c * (1.0 / (6.0 * a));
}

}  // namespace Atoll::ecosystem
