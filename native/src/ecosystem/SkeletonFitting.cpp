/// @file SkeletonFitting.cpp
/// @brief Curve and region skeletons fitted to the skeleton fitting function Γ by the modified
/// active-contour energies of thesis §3.4.2 (see SkeletonFitting.h for the energies, the signs and
/// the descent), and the seeds the spawner starts them from.
#include "atoll/ecosystem/SkeletonFitting.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "atoll/core/Error.h"

namespace Atoll::ecosystem {
namespace {

constexpr int kResampleEvery = 10;        // iterations between two even resamplings
constexpr double kMoveShare = 0.3;        // largest move as a share of the shortest segment
constexpr double kDifferenceStep = 1e-3;  // central-difference step, in cells

// F(x, y) = ∫ from the grid's left column to x of the bilinear Γ(·, y): the exact x-antiderivative,
// so that ∮ F dy over a counter-clockwise outline is the integral of the bilinear Γ inside it.
class XAntiderivative {
 public:
  explicit XAntiderivative(const FieldSampler& gamma) : gamma_(gamma), nodes_(gamma.field().geometry()) {
    const Grid<double>& f = gamma.field();
    const double cx = f.geometry().cellSize.x;
    for (int j = 0; j < f.ny(); ++j) {
      nodes_(0, j) = 0.0;
      for (int i = 1; i < f.nx(); ++i) nodes_(i, j) = nodes_(i - 1, j) + 0.5 * cx * (f(i - 1, j) + f(i, j));
    }
  }

  double operator()(Vec2 p) const {
    double unused = 0.0;
    return withValue(p, unused);
  }

  // The antiderivative at p, and Γ(p) into `value` (FieldSampler::value's bilinear formula, the
  // same bits): one cell lookup for both.
  double withValue(Vec2 p, double& value) const {
    const Grid<double>& f = gamma_.field();
    const GridGeometry& g = f.geometry();
    p = gamma_.clamp(p);
    const double fx = (p.x - g.origin.x) / g.cellSize.x, fy = (p.y - g.origin.y) / g.cellSize.y;
    const int i = std::clamp(static_cast<int>(std::floor(fx)), 0, g.nx - 2);
    const int j = std::clamp(static_cast<int>(std::floor(fy)), 0, g.ny - 2);
    const double t = std::clamp(fx - i, 0.0, 1.0), u = std::clamp(fy - j, 0.0, 1.0);
    const double f00 = f(i, j), f10 = f(i + 1, j), f01 = f(i, j + 1), f11 = f(i + 1, j + 1);
    const double a = f00 + (f10 - f00) * t, b = f01 + (f11 - f01) * t;
    value = a + (b - a) * u;
    // ∫_0^t of (1 − τ) a + τ b dτ, times the cell width, on the rows j and j + 1.
    const double lower = nodes_(i, j) + g.cellSize.x * (t * f00 + 0.5 * t * t * (f10 - f00));
    const double upper = nodes_(i, j + 1) + g.cellSize.x * (t * f01 + 0.5 * t * t * (f11 - f01));
    return (1.0 - u) * lower + u * upper;
  }

 private:
  const FieldSampler& gamma_;
  Grid<double> nodes_;
};

// Sums over the segments and inner points of a polyline that the energy is made of.
struct Sums {
  double tension = 0.0;    // Σ |ΔP|² [m²]
  double bending = 0.0;    // Σ |Δ²P|² [m²]
  double length = 0.0;     // Σ |ΔP| [m]
  double border = 0.0;     // ∫_C Γ ds [Γ m]
  double slope = 0.0;      // Σ ⟨ΔP, ∇Γ⟩ [Γ]
  double inside = 0.0;     // ∮ F dy [Γ m²] (counter-clockwise sense)
  double twiceArea = 0.0;  // Σ cross(Pk, Pk+1) [m²]

  Sums& operator+=(const Sums& o) {
    tension += o.tension, bending += o.bending, length += o.length, border += o.border;
    slope += o.slope, inside += o.inside, twiceArea += o.twiceArea;
    return *this;
  }
  Sums& operator-=(const Sums& o) {
    tension -= o.tension, bending -= o.bending, length -= o.length, border -= o.border;
    slope -= o.slope, inside -= o.inside, twiceArea -= o.twiceArea;
    return *this;
  }
};

struct Weights {
  double internal, border, slope, inside, shape;
};

// The discrete snake energy of an open curve or a closed outline of a fixed number of points.
class SnakeEnergy {
 public:
  SnakeEnergy(const FieldSampler& gamma, const FitSettings& s, bool closed, double target, int points)
      : gamma_(gamma), closed_(closed), target_(target) {
    segments_ = closed ? points : points - 1;
    du_ = 1.0 / segments_;
    reference_ = closed ? 2.0 * std::sqrt(std::numbers::pi * target) : target;
    pieces_ = std::clamp(static_cast<int>(std::ceil(reference_ / segments_ / (0.5 * gamma.cell()))), 1, 8);
    if (closed) {
      weights_ = {s.alphaInternal, s.lambdaBorder, 0.0, s.lambdaInside, s.alphaShape};
      if (s.lambdaInside != 0.0) antiderivative_.emplace(gamma);
    } else {
      weights_ = {s.alphaInternal, s.alphaExternal, s.alphaGradient, 0.0, s.alphaShape};
    }
  }

  int size() const { return closed_ ? segments_ : segments_ + 1; }

  double energy(const Sums& s) const {
    const double l2 = reference_ * reference_;
    double e = weights_.internal * (s.tension / (l2 * du_) + s.bending / (l2 * du_ * du_ * du_));
    e -= weights_.border * s.border / reference_;
    if (closed_) {
      const double area = 0.5 * s.twiceArea;
      e -= weights_.inside * (area < 0.0 ? -s.inside : s.inside) / target_;
      const double miss = (std::abs(area) - target_) / target_;
      e += weights_.shape * miss * miss;
    } else {
      e -= weights_.slope * s.slope / reference_;
      const double miss = (s.length - target_) / target_;
      e += weights_.shape * miss * miss;
    }
    return e;
  }

  Sums total(const std::vector<Vec2>& p) const {
    Sums s;
    for (int k = 0; k < segments_; ++k) s += segment(p[k], p[next(k)]);
    for (int k = 0; k < size(); ++k) {
      if (inner(k)) s.bending += bend(p, k);
    }
    return s;
  }

  // The part of the sums that depends on point k; `segments`, when given, holds segment k
  // (from point k to the next) of p as segment() makes it.
  Sums local(const std::vector<Vec2>& p, int k, const std::vector<Sums>* segments = nullptr) const {
    Sums s;
    const auto seg = [&](int from) {
      return segments ? (*segments)[static_cast<std::size_t>(from)] : segment(p[from], p[next(from)]);
    };
    if (closed_ || k > 0) s += seg(previous(k));
    if (closed_ || k + 1 < size()) s += seg(k);
    for (int d = -1; d <= 1; ++d) {
      const int c = closed_ ? (k + d + size()) % size() : k + d;
      if (c >= 0 && c < size() && inner(c)) s.bending += bend(p, c);
    }
    return s;
  }

  // ∂E/∂Pk for every k by central differences of the discrete energy.
  std::vector<Vec2> gradient(std::vector<Vec2>& p, const Sums& sums) const {
    const double h = kDifferenceStep * gamma_.cell();
    std::vector<Vec2> g(p.size());
    std::vector<Sums> segments(static_cast<std::size_t>(segments_));  // of p unmoved, for the bases
    for (int k = 0; k < segments_; ++k) segments[static_cast<std::size_t>(k)] = segment(p[k], p[next(k)]);
    for (int k = 0; k < size(); ++k) {
      const Vec2 keep = p[k];
      const Sums base = local(p, k, &segments);
      const auto at = [&](Vec2 q) {
        p[k] = q;
        Sums s = sums;
        s -= base;
        s += local(p, k);
        return energy(s);
      };
      g[k].x = (at(keep + Vec2{h, 0.0}) - at(keep - Vec2{h, 0.0})) / (2.0 * h);
      g[k].y = (at(keep + Vec2{0.0, h}) - at(keep - Vec2{0.0, h})) / (2.0 * h);
      p[k] = keep;
    }
    return g;
  }

 private:
  int next(int k) const { return closed_ ? (k + 1) % segments_ : k + 1; }
  int previous(int k) const { return closed_ ? (k + segments_ - 1) % segments_ : k - 1; }
  bool inner(int k) const { return closed_ || (k > 0 && k < segments_); }

  double bend(const std::vector<Vec2>& p, int k) const {
    const Vec2 d = p[next(k)] - p[k] * 2.0 + p[previous(k)];
    return length2(d);
  }

  Sums segment(Vec2 a, Vec2 b) const {
    Sums s;
    const Vec2 d = b - a;
    s.tension = length2(d);
    s.length = Atoll::length(d);
    s.twiceArea = cross(a, b);
    const double w = 1.0 / pieces_;
    if (weights_.border != 0.0 && antiderivative_) {  // a region's outline: both from one lookup per point
      const XAntiderivative& f = *antiderivative_;
      double va = 0.0, vb = 0.0, v = 0.0;
      const double fa = f.withValue(a, va), fb = f.withValue(b, vb);
      double border = 0.5 * (va + vb), inside = 0.5 * (fa + fb);
      for (int q = 1; q < pieces_; ++q) {
        inside += f.withValue(a + d * (q * w), v);
        border += v;
      }
      s.border = border * w * s.length;
      s.inside = inside * w * d.y;
      if (weights_.slope != 0.0) {
        Vec2 sum;
        for (int q = 0; q < pieces_; ++q) sum += gamma_.gradient(a + d * ((q + 0.5) * w));
        s.slope = dot(d, sum) * w;
      }
      return s;
    }
    if (weights_.border != 0.0) {
      double sum = 0.5 * (gamma_.value(a) + gamma_.value(b));
      for (int q = 1; q < pieces_; ++q) sum += gamma_.value(a + d * (q * w));
      s.border = sum * w * s.length;
    }
    if (weights_.slope != 0.0) {
      Vec2 sum;
      for (int q = 0; q < pieces_; ++q) sum += gamma_.gradient(a + d * ((q + 0.5) * w));
      s.slope = dot(d, sum) * w;
    }
    if (antiderivative_) {
      const XAntiderivative& f = *antiderivative_;
      double sum = 0.5 * (f(a) + f(b));
      for (int q = 1; q < pieces_; ++q) sum += f(a + d * (q * w));
      s.inside = sum * w * d.y;
    }
    return s;
  }

  const FieldSampler& gamma_;
  bool closed_;
  double target_;
  int segments_ = 1;
  double du_ = 1.0;
  double reference_ = 1.0;
  int pieces_ = 1;
  Weights weights_{};
  std::optional<XAntiderivative> antiderivative_;
};

// The points of `p` evenly spaced by arc length, `count` of them (an open curve keeps its ends).
std::vector<Vec2> resampled(const std::vector<Vec2>& p, bool closed, int count) {
  const std::size_t n = p.size(), segments = closed ? n : n - 1;
  std::vector<double> run(segments + 1, 0.0);
  for (std::size_t k = 0; k < segments; ++k) run[k + 1] = run[k] + length(p[(k + 1) % n] - p[k]);
  const double total = run.back();
  if (!(total > 0.0)) return p;
  std::vector<Vec2> out;
  out.reserve(static_cast<std::size_t>(count));
  const int steps = closed ? count : count - 1;
  std::size_t k = 0;
  for (int q = 0; q < count; ++q) {
    if (!closed && q == count - 1) {
      out.push_back(p.back());
      break;
    }
    const double at = total * q / steps;
    while (k + 1 < segments && run[k + 1] <= at) ++k;
    const double l = run[k + 1] - run[k];
    const double t = l > 0.0 ? std::clamp((at - run[k]) / l, 0.0, 1.0) : 0.0;
    const Vec2 a = p[k], b = p[(k + 1) % n];
    out.push_back(a + (b - a) * t);
  }
  return out;
}

// Solves a[k] x[k-1] + b[k] x[k] + c[k] x[k+1] = r[k] (a[0], c[n-1] unused) in place of r.
void solveTridiagonal(const std::vector<double>& a, std::vector<double> b, const std::vector<double>& c, std::vector<Vec2>& r) {
  const std::size_t n = r.size();
  for (std::size_t k = 1; k < n; ++k) {
    const double w = a[k] / b[k - 1];
    b[k] -= w * c[k - 1];
    r[k] = r[k] - r[k - 1] * w;
  }
  r[n - 1] = r[n - 1] * (1.0 / b[n - 1]);
  for (std::size_t k = n - 1; k-- > 0;) r[k] = (r[k] - r[k + 1] * c[k]) * (1.0 / b[k]);
}

// The Sobolev direction (I + μ K)⁻¹ g, K the Laplacian of the path (open) or cycle (closed) of
// points, μ = (n / 4)²: symmetric positive definite, so it is still a descent direction.
std::vector<Vec2> smoothed(std::vector<Vec2> g, bool closed) {
  const std::size_t n = g.size();
  const double mu = (n / 4.0) * (n / 4.0);
  std::vector<double> a(n, -mu), b(n, 1.0 + 2.0 * mu), c(n, -mu);
  if (!closed) {
    b.front() = b.back() = 1.0 + mu;
    solveTridiagonal(a, b, c, g);
    return g;
  }
  // Cyclic system by Sherman-Morrison: corners M[0][n-1] = M[n-1][0] = −μ.
  const double corner = -mu, gammaSM = -b[0];
  std::vector<double> bb = b;
  bb[0] -= gammaSM;
  bb[n - 1] -= corner * corner / gammaSM;
  std::vector<Vec2> u(n);
  u[0] = {gammaSM, gammaSM};
  u[n - 1] = {corner, corner};
  solveTridiagonal(a, bb, c, g);
  solveTridiagonal(a, bb, c, u);
  const Vec2 num = g[0] + g[n - 1] * (corner / gammaSM), den = u[0] + u[n - 1] * (corner / gammaSM);
  const Vec2 fact{num.x / (1.0 + den.x), num.y / (1.0 + den.y)};
  for (std::size_t k = 0; k < n; ++k) g[k] = g[k] - Vec2{u[k].x * fact.x, u[k].y * fact.y};
  return g;
}

void checkSettings(const FitSettings& s) {
  if (s.iterations < 0) throw InputError("settings.iterations", "must be >= 0, got " + std::to_string(s.iterations));
  if (!(s.step >= 0.0) || !std::isfinite(s.step))
    throw InputError("settings.step", "must be >= 0 and finite, got " + valueText(s.step));
  if (!(s.tolerance > 0.0) || !std::isfinite(s.tolerance))
    throw InputError("settings.tolerance", "must be > 0 and finite, got " + valueText(s.tolerance));
  const std::pair<const char*, double> weights[] = {
      {"settings.alpha_internal", s.alphaInternal}, {"settings.alpha_external", s.alphaExternal},
      {"settings.alpha_shape", s.alphaShape},       {"settings.alpha_gradient", s.alphaGradient},
      {"settings.lambda_inside", s.lambdaInside},   {"settings.lambda_border", s.lambdaBorder}};
  for (const auto& [name, w] : weights) {
    if (!(w >= 0.0) || !std::isfinite(w)) throw InputError(name, "must be >= 0 and finite, got " + valueText(w));
  }
  if (s.samples < 4 || s.samples > 4096)
    throw InputError("settings.samples", "must be in [4, 4096], got " + std::to_string(s.samples));
}

void checkSkeleton(const Skeleton& s, SkeletonKind kind) {
  if (s.kind != kind) throw InputError("skeleton", kind == SkeletonKind::Curve ? "must be a curve" : "must be a region");
  if (!isWellFormed(s)) throw InputError("skeleton", "is not well formed (too few, repeated or non-finite points)");
  if (kind == SkeletonKind::Region && selfIntersects(s)) throw InputError("skeleton", "outline crosses itself");
}

void checkTarget(const char* name, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) throw InputError(name, "must be > 0 and finite, got " + valueText(v));
}

double shortestSegment(const std::vector<Vec2>& p, bool closed) {
  double best = INFINITY;
  const std::size_t n = p.size(), segments = closed ? n : n - 1;
  for (std::size_t k = 0; k < segments; ++k) best = std::min(best, length(p[(k + 1) % n] - p[k]));
  return best;
}

bool crosses(const std::vector<Vec2>& p, bool closed) {
  return selfIntersects(Skeleton{closed ? SkeletonKind::Region : SkeletonKind::Curve, p});
}

// Steepest descent of the snake energy with step control (see SkeletonFitting.h). Curves may
// cross themselves (a meandering river may loop); outlines may not.
FitReport descend(Skeleton& skeleton, const FieldSampler& gamma, double target, const FitSettings& settings) {
  const bool closed = skeleton.kind == SkeletonKind::Region;
  const SnakeEnergy snake(gamma, settings, closed, target, settings.samples);
  const double cell = gamma.cell(), maxStep = settings.step > 0.0 ? settings.step : cell;
  const double smallest = settings.tolerance * cell;
  const auto notify = [&](const std::vector<Vec2>& p) {
    if (settings.onStep) settings.onStep(Skeleton{skeleton.kind, p});
  };
  // Even resampling unless it would make an outline cross itself or repeat a point.
  const auto resample = [&](std::vector<Vec2>& p) {
    std::vector<Vec2> r = resampled(p, closed, settings.samples);
    if (static_cast<int>(r.size()) != settings.samples || !isWellFormed(Skeleton{skeleton.kind, r})) return false;
    if (closed && crosses(r, closed)) return false;
    p = std::move(r);
    return true;
  };

  std::vector<Vec2> p = skeleton.points;
  for (Vec2& v : p) v = gamma.clamp(v);
  if (!resample(p) || !isWellFormed(Skeleton{skeleton.kind, p}) || (closed && crosses(p, closed)))
    throw InputError("skeleton", "cannot be resampled to settings.samples points inside the field's bounds");
  notify(p);

  FitReport report;
  Sums sums = snake.total(p);
  double energy = snake.energy(sums);
  double tau = maxStep;
  for (int it = 0; it < settings.iterations && !report.converged; ++it) {
    report.iterations = it + 1;
    if (it > 0 && it % kResampleEvery == 0 && resample(p)) {
      sums = snake.total(p);
      energy = snake.energy(sums);
      notify(p);
    }
    const std::vector<Vec2> g = smoothed(snake.gradient(p, sums), closed);
    double largest = 0.0;
    for (const Vec2& v : g) largest = std::max(largest, length(v));
    if (!(largest > 0.0) || !std::isfinite(largest)) {
      report.converged = true;
      break;
    }
    while (true) {
      const double move = std::min(tau, kMoveShare * shortestSegment(p, closed));
      if (!(move >= smallest)) {
        report.converged = true;
        break;
      }
      std::vector<Vec2> trial(p.size());
      for (std::size_t k = 0; k < p.size(); ++k) trial[k] = gamma.clamp(p[k] - g[k] * (move / largest));
      const Sums trialSums = snake.total(trial);
      const double trialEnergy = snake.energy(trialSums);
      if (trialEnergy < energy) {
        if (closed && crosses(trial, closed)) {
          ++report.rejectedCrossings;  // the infinite penalty of a crossing outline
        } else {
          p = std::move(trial);
          sums = trialSums;
          energy = trialEnergy;
          tau = std::min(1.5 * tau, maxStep);
          notify(p);
          break;
        }
      }
      tau *= 0.5;
    }
  }
  if (resample(p)) notify(p);
  skeleton.points = std::move(p);
  report.energy = snake.energy(snake.total(skeleton.points));
  return report;
}

}  // namespace

FitReport fitCurve(Skeleton& curve, const FieldSampler& gamma, double targetLength, const FitSettings& settings) {
  checkSettings(settings);
  checkTarget("target_length", targetLength);
  checkSkeleton(curve, SkeletonKind::Curve);
  return descend(curve, gamma, targetLength, settings);
}

FitReport fitRegion(Skeleton& region, const FieldSampler& gamma, double targetArea, const FitSettings& settings) {
  checkSettings(settings);
  checkTarget("target_area", targetArea);
  checkSkeleton(region, SkeletonKind::Region);
  return descend(region, gamma, targetArea, settings);
}

double curveEnergy(const Skeleton& curve, const FieldSampler& gamma, double targetLength, const FitSettings& settings) {
  checkSettings(settings);
  checkTarget("target_length", targetLength);
  checkSkeleton(curve, SkeletonKind::Curve);
  const SnakeEnergy snake(gamma, settings, false, targetLength, static_cast<int>(curve.points.size()));
  return snake.energy(snake.total(curve.points));
}

double regionEnergy(const Skeleton& region, const FieldSampler& gamma, double targetArea, const FitSettings& settings) {
  checkSettings(settings);
  checkTarget("target_area", targetArea);
  checkSkeleton(region, SkeletonKind::Region);
  const SnakeEnergy snake(gamma, settings, true, targetArea, static_cast<int>(region.points.size()));
  return snake.energy(snake.total(region.points));
}

Vec2 contourDirection(const FieldSampler& gamma, Vec2 p) {
  const Vec2 g = gamma.gradient(p);
  const double n = length(g);
  return n > 0.0 ? Vec2{-g.y / n, g.x / n} : Vec2{1.0, 0.0};
}

Skeleton initialCurve(Vec2 seed, Vec2 direction, double length, int samples) {
  if (!isFinite(seed)) throw InputError("seed", "must be finite");
  const double n = Atoll::length(direction);
  if (!(n > 0.0) || !std::isfinite(n)) throw InputError("direction", "must be a non-zero finite vector");
  checkTarget("length", length);
  if (samples < 2 || samples > 4096) throw InputError("samples", "must be in [2, 4096], got " + std::to_string(samples));
  const Vec2 d = direction * (1.0 / n), start = seed - d * (0.5 * length);
  Skeleton s{SkeletonKind::Curve, {}};
  for (int k = 0; k < samples; ++k) s.points.push_back(start + d * (length * k / (samples - 1)));
  return s;
}

Skeleton initialRegion(Vec2 seed, double area, int samples) {
  if (!isFinite(seed)) throw InputError("seed", "must be finite");
  checkTarget("area", area);
  if (samples < 3 || samples > 4096) throw InputError("samples", "must be in [3, 4096], got " + std::to_string(samples));
  const double r = std::sqrt(area / std::numbers::pi);
  Skeleton s{SkeletonKind::Region, {}};
  for (int k = 0; k < samples; ++k) {
    const double a = 2.0 * std::numbers::pi * k / samples;
    s.points.push_back(seed + Vec2{r * std::cos(a), r * std::sin(a)});
  }
  return s;
}

}  // namespace Atoll::ecosystem
