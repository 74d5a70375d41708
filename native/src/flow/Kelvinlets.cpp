#include "atoll/flow/Kelvinlets.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "FlowGrid.h"
#include "atoll/core/Error.h"

namespace Atoll::flow {
namespace {

using detail::finite;

constexpr double kInf = std::numeric_limits<double>::infinity();

void checkRadius(double eps, const std::string& field) {
  if (!(eps > 0.0) || !std::isfinite(eps)) throw InputError(field, "must be positive and finite, got " + valueText(eps));
}

void checkMaterial(double mu, double nu, const std::string& prefix) {
  if (!(mu > 0.0) || !std::isfinite(mu)) throw InputError(prefix + "mu", "must be positive and finite, got " + valueText(mu));
  if (!(nu >= 0.0 && nu <= 0.5)) throw InputError(prefix + "nu", "must be in [0, 0.5], got " + valueText(nu));
}

void checkFinite(double v, const std::string& field) {
  if (!std::isfinite(v)) throw InputError(field, "must be finite, got " + valueText(v));
}

void checkFinite(const Vec3& v, const std::string& field) {
  if (!finite(v)) throw InputError(field, "must be finite");
}

// a = 1 / (4 pi mu), b = a / (4 (1 - nu)).
double coefA(double mu) { return 1.0 / (4.0 * std::numbers::pi * mu); }
double coefB(double a, double nu) { return a / (4.0 * (1.0 - nu)); }

// rho (1 / rho_eps^3 + 3 / (2 rho_eps^5)) at eps = 1: the scale brush's shape along a ray.
double scaleShape(double rho) {
  const double u = rho * rho + 1.0;
  const double re3 = u * std::sqrt(u);
  return rho / re3 * (1.0 + 1.5 / u);
}

// Smallest x >= lo with f(x) <= target, f decreasing on [lo, inf) and f(lo) > target.
template <class F>
double decreasingRoot(F&& f, double lo, double target) {
  double hi = std::max(2.0 * lo, 1.0);
  while (f(hi) > target) hi *= 2.0;
  for (int it = 0; it < 200 && hi - lo > 1e-12 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) > target ? lo : hi) = mid;
  }
  return hi;
}

// Cut-off distance [m] of a normalised brush: beyond it, the speed is below `fraction` of the
// peak in every direction.
double cutoffDistance(KelvinletKind kind, double eps, double a, double b, double fraction) {
  if (fraction <= 0.0) return kInf;
  if (kind == KelvinletKind::Grab) {
    // Largest eigenvalue of the matrix over its value at 0 (rho in radii):
    // (1 / x + (1/2 - b/a) / x^3) / (3/2 - b/a), x = sqrt(rho^2 + 1).
    const double beta = b / a;
    auto ratio = [beta](double rho) {
      const double x = std::sqrt(rho * rho + 1.0);
      return (1.0 / x + (0.5 - beta) / (x * x * x)) / (1.5 - beta);
    };
    return eps * decreasingRoot(ratio, 0.0, fraction);
  }
  const double peak = scaleKelvinletPeakShape();
  return eps * decreasingRoot([peak](double rho) { return scaleShape(rho) / peak; }, scaleKelvinletPeakRadius(), fraction);
}

}  // namespace

Vec3 grabKelvinlet(const Vec3& r, double eps, const Vec3& force, double mu, double nu) {
  checkFinite(r, "r");
  checkRadius(eps, "radius");
  checkFinite(force, "force");
  checkMaterial(mu, nu, "");
  const double a = coefA(mu), b = coefB(a, nu);
  const double re2 = glm::dot(r, r) + eps * eps, re = std::sqrt(re2), re3 = re2 * re;
  return ((a - b) / re + a * eps * eps / (2.0 * re3)) * force + (b / re3 * glm::dot(r, force)) * r;
}

Vec3 scaleKelvinlet(const Vec3& r, double eps, double s, double mu, double nu) {
  checkFinite(r, "r");
  checkRadius(eps, "radius");
  checkFinite(s, "s");
  checkMaterial(mu, nu, "");
  const double a = coefA(mu), b = coefB(a, nu);
  const double re2 = glm::dot(r, r) + eps * eps, re = std::sqrt(re2), re3 = re2 * re, re5 = re3 * re2;
  return ((2.0 * b - a) * (1.0 / re3 + 3.0 * eps * eps / (2.0 * re5)) * s) * r;
}

double scaleKelvinletPeakRadius() { return std::sqrt((std::sqrt(69.0) - 7.0) / 4.0); }

double scaleKelvinletPeakShape() { return scaleShape(scaleKelvinletPeakRadius()); }

Vec3 KelvinletFlow::Brush::at(const Vec3& r, const Vec3& force) const {
  const double re2 = glm::dot(r, r) + eps2, re = std::sqrt(re2), re3 = re2 * re;
  if (kind == KelvinletKind::Grab) return (c1 / re + c2 * eps2 / re3) * force + (c3 / re3 * glm::dot(r, force)) * r;
  return (k / re3 * (1.0 + 1.5 * eps2 / re2)) * r;
}

namespace {

// A normalised brush from the artist's parameters (errors name prefix + field); for grab,
// *forceScale receives |F| per unit direction.
template <class Brush>
Brush makeBrush(KelvinletKind kind, double eps, double strength, double mu, double nu, double fraction, const std::string& prefix,
                double* forceScale) {
  checkRadius(eps, prefix + "radius");
  checkFinite(strength, prefix + "strength");
  checkMaterial(mu, nu, prefix);
  if (kind != KelvinletKind::Grab && kind != KelvinletKind::Scale) throw InputError(prefix + "kind", "unknown kind");
  const double a = coefA(mu), b = coefB(a, nu);
  Brush brush{};
  brush.kind = kind;
  brush.eps2 = eps * eps;
  brush.c1 = a - b;
  brush.c2 = 0.5 * a;
  brush.c3 = b;
  brush.k = strength * eps * eps / scaleKelvinletPeakShape();
  brush.cutoff = cutoffDistance(kind, eps, a, b, fraction);
  *forceScale = strength * eps / (1.5 * a - b);  // |g_eps(0)| = ((a - b) + a / 2) |F| / eps
  return brush;
}

}  // namespace

KelvinletFlow::KelvinletFlow(const std::vector<PointKelvinlet>& points, const std::vector<CurveKelvinlet>& curves,
                             double cutoffFraction) {
  if (!(cutoffFraction >= 0.0 && cutoffFraction < 1.0))
    throw InputError("cutoffFraction", "must be in [0, 1), got " + valueText(cutoffFraction));
  points_.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const PointKelvinlet& in = points[i];
    const std::string prefix = "points[" + std::to_string(i) + "].";
    checkFinite(in.centre, prefix + "centre");
    double forceScale = 0.0;
    Point pt;
    static_cast<Brush&>(pt) =
        makeBrush<Brush>(in.kind, in.radius, in.strength, in.mu, in.nu, cutoffFraction, prefix, &forceScale);
    pt.centre = in.centre;
    pt.force = Vec3(0.0);
    if (in.kind == KelvinletKind::Grab) {
      const double len = glm::length(in.direction);
      if (!finite(in.direction) || !(len > 0.0) || !std::isfinite(len))
        throw InputError(prefix + "direction", "must be finite and non-zero");
      pt.force = in.direction * (forceScale / len);
    }
    points_.push_back(pt);
  }
  curves_.reserve(curves.size());
  for (std::size_t i = 0; i < curves.size(); ++i) {
    const CurveKelvinlet& in = curves[i];
    const std::string prefix = "curves[" + std::to_string(i) + "].";
    if (in.polyline.size() < 2)
      throw InputError(prefix + "polyline", "needs at least 2 points, got " + std::to_string(in.polyline.size()));
    Curve c;
    for (std::size_t k = 0; k < in.polyline.size(); ++k) {
      const Vec3& q = in.polyline[k];
      checkFinite(q, prefix + "polyline[" + std::to_string(k) + "]");
      if (c.points.empty() || q != c.points.back()) c.points.push_back(q);  // drop repeated points
    }
    if (c.points.size() < 2) throw InputError(prefix + "polyline", "all points are the same");
    double forceScale = 0.0;
    c.brush = makeBrush<Brush>(in.kind, in.radius, in.strength, in.mu, in.nu, cutoffFraction, prefix, &forceScale);
    c.tangents.reserve(c.points.size() - 1);
    for (std::size_t k = 0; k + 1 < c.points.size(); ++k) {
      const Vec3 e = c.points[k + 1] - c.points[k];
      const double len = glm::length(e);
      if (!(len > 0.0) || !std::isfinite(len))
        throw InputError(prefix + "polyline[" + std::to_string(k + 1) + "]", "segment length must be positive and finite");
      c.tangents.push_back(e * (forceScale / len));
    }
    c.reach.min = c.reach.max = c.points.front();
    for (const Vec3& q : c.points) {
      c.reach.min = glm::min(c.reach.min, q);
      c.reach.max = glm::max(c.reach.max, q);
    }
    c.reach.min -= Vec3(c.brush.cutoff);
    c.reach.max += Vec3(c.brush.cutoff);
    curves_.push_back(std::move(c));
  }
  bucketPoints();
}

void KelvinletFlow::bucketPoints() {
  double lo[2] = {kInf, kInf}, hi[2] = {-kInf, -kInf}, reach = 0.0;
  std::size_t bounded = 0;
  for (const Point& pt : points_) {
    if (!std::isfinite(pt.cutoff)) continue;
    ++bounded;
    reach += pt.cutoff;
    for (int a = 0; a < 2; ++a) {
      lo[a] = std::min(lo[a], pt.centre[a] - pt.cutoff);
      hi[a] = std::max(hi[a], pt.centre[a] + pt.cutoff);
    }
  }
  for (std::uint32_t i = 0; i < points_.size(); ++i) {
    if (!std::isfinite(points_[i].cutoff)) everywhere_.push_back(i);
  }
  if (bounded < 16) {  // a plain scan is as fast: every point everywhere
    everywhere_.clear();
    for (std::uint32_t i = 0; i < points_.size(); ++i) everywhere_.push_back(i);
    return;
  }
  constexpr int kMaxBucketsPerSide = 128;
  const double extent = std::max(hi[0] - lo[0], hi[1] - lo[1]);
  bucketSize_ = std::max(0.5 * reach / double(bounded), extent / kMaxBucketsPerSide);  // half the mean reach
  if (!(bucketSize_ > 0.0) || !std::isfinite(bucketSize_)) {
    everywhere_.clear();
    for (std::uint32_t i = 0; i < points_.size(); ++i) everywhere_.push_back(i);
    return;
  }
  bucketOrigin_ = {lo[0], lo[1]};
  bucketsX_ = std::max(1, static_cast<int>(std::ceil((hi[0] - lo[0]) / bucketSize_)));
  bucketsY_ = std::max(1, static_cast<int>(std::ceil((hi[1] - lo[1]) / bucketSize_)));
  buckets_.assign(static_cast<std::size_t>(bucketsX_) * bucketsY_, {});
  for (std::uint32_t i = 0; i < points_.size(); ++i) {  // in index order: every list stays sorted
    const Point& pt = points_[i];
    if (!std::isfinite(pt.cutoff)) {
      for (auto& b : buckets_) b.push_back(i);
      continue;
    }
    const int x0 = std::clamp(static_cast<int>(std::floor((pt.centre.x - pt.cutoff - lo[0]) / bucketSize_)), 0, bucketsX_ - 1);
    const int x1 = std::clamp(static_cast<int>(std::floor((pt.centre.x + pt.cutoff - lo[0]) / bucketSize_)), 0, bucketsX_ - 1);
    const int y0 = std::clamp(static_cast<int>(std::floor((pt.centre.y - pt.cutoff - lo[1]) / bucketSize_)), 0, bucketsY_ - 1);
    const int y1 = std::clamp(static_cast<int>(std::floor((pt.centre.y + pt.cutoff - lo[1]) / bucketSize_)), 0, bucketsY_ - 1);
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) buckets_[static_cast<std::size_t>(y) * bucketsX_ + x].push_back(i);
    }
  }
}

const std::vector<std::uint32_t>& KelvinletFlow::pointsNear(const Vec3& p) const {
  if (buckets_.empty()) return everywhere_;
  const double fx = (p.x - bucketOrigin_.x) / bucketSize_, fy = (p.y - bucketOrigin_.y) / bucketSize_;
  if (!(fx >= 0.0 && fy >= 0.0 && fx < bucketsX_ && fy < bucketsY_)) return everywhere_;  // beyond every cut-off
  return buckets_[static_cast<std::size_t>(fy) * bucketsX_ + static_cast<std::size_t>(fx)];
}

Vec3 KelvinletFlow::velocity(const Vec3& p) const {
  Vec3 v(0.0);
  for (std::uint32_t i : pointsNear(p)) {
    const Point& pt = points_[i];
    const Vec3 r = p - pt.centre;
    if (glm::dot(r, r) >= pt.cutoff * pt.cutoff) continue;
    v += pt.at(r, pt.force);
  }
  for (const Curve& c : curves_) {
    if (!c.reach.contains(p)) continue;
    double best = kInf;
    Vec3 bestR(0.0);
    std::size_t bestK = 0;
    for (std::size_t k = 0; k + 1 < c.points.size(); ++k) {
      const Vec3 a = c.points[k], e = c.points[k + 1] - a;
      const double t = std::clamp(glm::dot(p - a, e) / glm::dot(e, e), 0.0, 1.0);
      const Vec3 r = p - (a + t * e);
      const double d2 = glm::dot(r, r);
      if (d2 < best) {
        best = d2;
        bestR = r;
        bestK = k;
      }
    }
    if (best >= c.brush.cutoff * c.brush.cutoff) continue;
    v += c.brush.at(bestR, c.tangents[bestK]);
  }
  return v;
}

}  // namespace Atoll::flow
