#pragma once
/// @file CatmullRom.h
/// @brief Centripetal Catmull-Rom splines through hand-drawn points, resampled by arc length,
/// in the plane (wind strokes, Vec2) or in space (flow strokes, Vec3).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "atoll/core/Error.h"
#include "atoll/core/Vec2.h"
#include "atoll/core/Vec3.h"

namespace Atoll {

/// @brief A curve sampled at (nearly) uniform arc length, with unit tangents at the samples.
template <class V>
struct CurveSamples {
  std::vector<V> points;    ///< samples along the curve [m]
  std::vector<V> tangents;  ///< unit tangent C'/|C'| at each sample
  double length = 0.0;      ///< arc length [m]
};

/// @brief A plane curve's samples.
using SampledCurve = CurveSamples<Vec2>;

/// @brief Most samples one curve can ever be given (twice limits::kMaxCurveSamples: the spline
/// may be longer than the control polygon the callers measure).
inline constexpr double kCurveSampleCap = 2e6;

namespace detail {
inline double norm(Vec2 v) { return length(v); }
inline double norm(const Vec3& v) { return glm::length(v); }

// One centripetal Catmull-Rom segment between p1 and p2 (Barry-Goldman pyramid), at u in [0, 1].
template <class V>
V centripetal(const V& p0, const V& p1, const V& p2, const V& p3, double u) {
  auto knot = [](const V& a, const V& b) { return std::max(std::sqrt(norm(b - a)), 1e-9); };
  const double t0 = 0.0, t1 = t0 + knot(p0, p1), t2 = t1 + knot(p1, p2), t3 = t2 + knot(p2, p3);
  const double t = t1 + u * (t2 - t1);
  const V a1 = p0 * ((t1 - t) / (t1 - t0)) + p1 * ((t - t0) / (t1 - t0));
  const V a2 = p1 * ((t2 - t) / (t2 - t1)) + p2 * ((t - t1) / (t2 - t1));
  const V a3 = p2 * ((t3 - t) / (t3 - t2)) + p3 * ((t - t2) / (t3 - t2));
  const V b1 = a1 * ((t2 - t) / (t2 - t0)) + a2 * ((t - t0) / (t2 - t0));
  const V b2 = a2 * ((t3 - t) / (t3 - t1)) + a3 * ((t - t1) / (t3 - t1));
  return b1 * ((t2 - t) / (t2 - t1)) + b2 * ((t - t1) / (t2 - t1));
}
}  // namespace detail

/// @brief Centripetal (alpha = 1/2) Catmull-Rom spline through `pts` — at least two points, no
/// two consecutive ones equal — which stays free of cusps and loops even when the points are
/// unevenly spaced, as hand-drawn strokes are. Samples are `spacing` [m] apart (nearly).
template <class V>
CurveSamples<V> sampleCentripetalCatmullRom(const std::vector<V>& pts, double spacing) {
  // Dense polyline along the spline; phantom end points mirror the first and last segments.
  std::vector<V> dense;
  const std::size_t n = pts.size();
  constexpr int kSub = 16;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const V p1 = pts[k], p2 = pts[k + 1];
    const V p0 = k > 0 ? pts[k - 1] : p1 * 2.0 - p2;
    const V p3 = k + 2 < n ? pts[k + 2] : p2 * 2.0 - p1;
    for (int s = 0; s < kSub; ++s) dense.push_back(detail::centripetal(p0, p1, p2, p3, double(s) / kSub));
  }
  dense.push_back(pts.back());

  std::vector<double> arc(dense.size(), 0.0);
  for (std::size_t k = 1; k < dense.size(); ++k) arc[k] = arc[k - 1] + detail::norm(dense[k] - dense[k - 1]);
  CurveSamples<V> out;
  out.length = arc.back();
  // Callers bound the sample count (limits::kMaxCurveSamples) with the field's name before
  // sampling; this keeps a NaN or huge ratio from ever reaching an int.
  const double wanted = out.length / spacing;
  if (!(wanted <= kCurveSampleCap))
    throw InputError("curve", "needs " + valueText(wanted) + " samples, at most " + valueText(kCurveSampleCap));
  const int count = std::max(2, static_cast<int>(std::ceil(wanted)) + 1);
  std::size_t seg = 0;
  for (int s = 0; s < count; ++s) {
    const double target = out.length * s / (count - 1);
    while (seg + 2 < dense.size() && arc[seg + 1] < target) ++seg;
    const double span = arc[seg + 1] - arc[seg];
    const double t = span > 0.0 ? std::clamp((target - arc[seg]) / span, 0.0, 1.0) : 0.0;
    out.points.push_back(dense[seg] * (1.0 - t) + dense[seg + 1] * t);
  }
  out.tangents.resize(out.points.size());
  for (std::size_t k = 0; k < out.points.size(); ++k) {
    const V d = out.points[std::min(k + 1, out.points.size() - 1)] - out.points[k > 0 ? k - 1 : 0];
    const double len = detail::norm(d);
    V fallback{};
    fallback.x = 1.0;
    out.tangents[k] = len > 0.0 ? d * (1.0 / len) : fallback;
  }
  return out;
}

/// @brief The plane spline through hand-drawn points: consecutive duplicates are ignored;
/// throws InputError(field) unless two distinct points remain, `spacing` [m] is positive and
/// the curve needs at most limits::kMaxCurveSamples samples.
SampledCurve sampleCatmullRom(const std::vector<Vec2>& controls, double spacing, const std::string& field = "curve");

}  // namespace Atoll
