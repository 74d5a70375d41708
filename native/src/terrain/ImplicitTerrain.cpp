#include "atoll/terrain/ImplicitTerrain.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "atoll/core/Error.h"

namespace Atoll::terrain {

// ---------------------------------------------------------------------------------------------
// Sdf tree

struct Sdf::Node {
  virtual ~Node() = default;
  virtual double eval(const Vec3& p) const = 0;
  virtual double lipschitz() const { return 1.0; }
};

namespace {

bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

std::string str(double v) { return std::to_string(v); }

struct HalfSpaceNode final : Sdf::Node {
  double height;
  explicit HalfSpaceNode(double h) : height(h) {}
  double eval(const Vec3& p) const override { return p.z - height; }
};

struct SphereNode final : Sdf::Node {
  Vec3 center;
  double radius;
  SphereNode(const Vec3& c, double r) : center(c), radius(r) {}
  double eval(const Vec3& p) const override { return glm::length(p - center) - radius; }
};

struct BoxNode final : Sdf::Node {
  Vec3 center, half;
  BoxNode(const Vec3& lo, const Vec3& hi) : center((lo + hi) * 0.5), half((hi - lo) * 0.5) {}
  double eval(const Vec3& p) const override {
    const Vec3 q = glm::abs(p - center) - half;
    const double outside = glm::length(glm::max(q, Vec3(0.0)));
    const double insideDistance = std::min(std::max(q.x, std::max(q.y, q.z)), 0.0);
    return outside + insideDistance;
  }
};

struct HeightFieldNode final : Sdf::Node {
  // Heights and their slopes (central differences, one-sided at the border) at the samples, all
  // interpolated bilinearly with clamped coordinates: f is continuous everywhere, also away
  // from the surface (a per-patch slope would jump across cell edges and show through the
  // metaballs that move the zero set off z = h).
  GridGeometry geometry;
  std::vector<double> h, gx, gy;
  explicit HeightFieldNode(const Grid<float>& heights) : geometry(heights.geometry()) {
    const GridGeometry& g = geometry;
    h.assign(heights.values().begin(), heights.values().end());
    gx.resize(h.size());
    gy.resize(h.size());
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const int il = std::max(i - 1, 0), ir = std::min(i + 1, g.nx - 1);
        const int jl = std::max(j - 1, 0), jr = std::min(j + 1, g.ny - 1);
        const std::size_t n = at(i, j);
        gx[n] = (h[at(ir, j)] - h[at(il, j)]) / ((ir - il) * g.cellSize.x);
        gy[n] = (h[at(i, jr)] - h[at(i, jl)]) / ((jr - jl) * g.cellSize.y);
      }
  }
  std::size_t at(int i, int j) const { return std::size_t(j) * std::size_t(geometry.nx) + std::size_t(i); }
  double eval(const Vec3& p) const override {
    const GridGeometry& g = geometry;
    const double u = std::clamp((p.x - g.origin.x) / g.cellSize.x, 0.0, g.nx - 1.0);
    const double v = std::clamp((p.y - g.origin.y) / g.cellSize.y, 0.0, g.ny - 1.0);
    const int i0 = std::min(static_cast<int>(u), g.nx - 2);
    const int j0 = std::min(static_cast<int>(v), g.ny - 2);
    const double fu = u - i0, fv = v - j0;
    const std::size_t n00 = at(i0, j0), n10 = n00 + 1, n01 = n00 + std::size_t(g.nx), n11 = n01 + 1;
    auto bilinear = [&](const std::vector<double>& f) {
      const double a = f[n00] + fu * (f[n10] - f[n00]), b = f[n01] + fu * (f[n11] - f[n01]);
      return a + fv * (b - a);
    };
    const double height = bilinear(h), sx = bilinear(gx), sy = bilinear(gy);
    return (p.z - height) / std::sqrt(1.0 + sx * sx + sy * sy);
  }
};

struct FunctionNode final : Sdf::Node {
  std::function<double(const Vec3&)> f;
  double bound;
  FunctionNode(std::function<double(const Vec3&)> fn, double l) : f(std::move(fn)), bound(l) {}
  double eval(const Vec3& p) const override { return f(p); }
  double lipschitz() const override { return bound; }
};

enum class Combine { Union, Intersection, Difference };

struct CombineNode final : Sdf::Node {
  std::shared_ptr<const Sdf::Node> a, b;  // never null: empty operands are folded away
  Combine op;
  CombineNode(std::shared_ptr<const Sdf::Node> x, std::shared_ptr<const Sdf::Node> y, Combine o)
      : a(std::move(x)), b(std::move(y)), op(o) {}
  double eval(const Vec3& p) const override {
    const double fa = a->eval(p), fb = b->eval(p);
    switch (op) {
      case Combine::Union:
        return std::min(fa, fb);
      case Combine::Intersection:
        return std::max(fa, fb);
      case Combine::Difference:
        return std::max(fa, -fb);
    }
    return fa;
  }
  double lipschitz() const override { return std::max(a->lipschitz(), b->lipschitz()); }
};

}  // namespace

Sdf Sdf::halfSpaceBelow(double height) {
  if (!std::isfinite(height)) throw InputError("sdf.plane.height", "must be finite, got " + str(height));
  return Sdf(std::make_shared<HalfSpaceNode>(height));
}

Sdf Sdf::sphere(const Vec3& center, double radius) {
  if (!finite(center)) throw InputError("sdf.sphere.center", "must be finite");
  if (!(radius > 0.0) || !std::isfinite(radius))
    throw InputError("sdf.sphere.radius", "must be positive and finite, got " + str(radius));
  return Sdf(std::make_shared<SphereNode>(center, radius));
}

Sdf Sdf::box(const Vec3& min, const Vec3& max) {
  if (!finite(min) || !finite(max)) throw InputError("sdf.box", "corners must be finite");
  if (!(min.x < max.x && min.y < max.y && min.z < max.z)) throw InputError("sdf.box", "min must be below max on every axis");
  return Sdf(std::make_shared<BoxNode>(min, max));
}

Sdf Sdf::heightField(const Grid<float>& heights) {
  const GridGeometry& g = heights.geometry();
  if (g.nx < 2 || g.ny < 2) throw InputError("sdf.heightField.grid", "needs at least 2 x 2 samples");
  if (heights.size() != g.count()) throw InputError("sdf.heightField.grid", "sample count does not match nx * ny");
  if (!(g.cellSize.x > 0.0) || !(g.cellSize.y > 0.0) || !std::isfinite(g.cellSize.x) || !std::isfinite(g.cellSize.y))
    throw InputError("sdf.heightField.cellSize", "must be positive and finite");
  if (!isFinite(g.origin)) throw InputError("sdf.heightField.origin", "must be finite");
  for (float h : heights.values())
    if (!std::isfinite(h)) throw InputError("sdf.heightField.heights", "contains a non-finite height");
  return Sdf(std::make_shared<HeightFieldNode>(heights));
}

Sdf Sdf::function(std::function<double(const Vec3&)> f, double lipschitz) {
  if (!f) throw InputError("sdf.function", "is empty");
  if (!(lipschitz > 0.0) || !std::isfinite(lipschitz))
    throw InputError("sdf.function.lipschitz", "must be positive and finite, got " + str(lipschitz));
  return Sdf(std::make_shared<FunctionNode>(std::move(f), lipschitz));
}

Sdf Sdf::unionOf(const Sdf& a, const Sdf& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  return Sdf(std::make_shared<CombineNode>(a.node_, b.node_, Combine::Union));
}

Sdf Sdf::intersectionOf(const Sdf& a, const Sdf& b) {
  if (a.empty() || b.empty()) return Sdf();
  return Sdf(std::make_shared<CombineNode>(a.node_, b.node_, Combine::Intersection));
}

Sdf Sdf::differenceOf(const Sdf& a, const Sdf& b) {
  if (a.empty() || b.empty()) return a;
  return Sdf(std::make_shared<CombineNode>(a.node_, b.node_, Combine::Difference));
}

double Sdf::operator()(const Vec3& p) const { return node_ ? node_->eval(p) : std::numeric_limits<double>::infinity(); }

double Sdf::lipschitz() const { return node_ ? node_->lipschitz() : 1.0; }

// ---------------------------------------------------------------------------------------------
// ImplicitTerrain

namespace {

constexpr std::int64_t kCellRange = std::int64_t(1) << 20;  // 21 bits per axis in the hash key

void checkLength(double v, const char* field) {
  if (!(v >= 0.0) || !std::isfinite(v))
    throw InputError(std::string("implicitTerrain.") + field, "must be >= 0 and finite (0: automatic), got " + str(v));
}

}  // namespace

ImplicitTerrain::ImplicitTerrain(Sdf base, const Box3& bounds, ImplicitTerrainOptions options)
    : base_(std::move(base)), bounds_(bounds), options_(std::move(options)) {
  if (base_.empty()) throw InputError("implicitTerrain.base", "is empty (no ground)");
  if (!finite(bounds.min) || !finite(bounds.max)) throw InputError("implicitTerrain.bounds", "must be finite");
  if (!(bounds.min.x < bounds.max.x && bounds.min.y < bounds.max.y && bounds.min.z < bounds.max.z))
    throw InputError("implicitTerrain.bounds", "min must be below max on every axis");
  checkLength(options_.minStep, "minStep");
  checkLength(options_.maxStep, "maxStep");
  checkLength(options_.surfaceTolerance, "surfaceTolerance");
  checkLength(options_.gradientStep, "gradientStep");
  checkLength(options_.metaballCellSize, "metaballCellSize");
  if (options_.volumeResolution < 2)
    throw InputError("implicitTerrain.volumeResolution", "must be >= 2, got " + std::to_string(options_.volumeResolution));

  const Vec3 size = bounds.size();
  const double diagonal = glm::length(size);
  if (options_.minStep == 0.0) options_.minStep = 1e-4 * diagonal;
  if (options_.maxStep == 0.0) options_.maxStep = 0.02 * diagonal;
  if (options_.surfaceTolerance == 0.0) options_.surfaceTolerance = 1e-9 * diagonal;
  if (options_.gradientStep == 0.0) options_.gradientStep = 1e-5 * diagonal;
  if (options_.maxStep < options_.minStep)
    throw InputError("implicitTerrain.maxStep",
                     "must be >= minStep (" + str(options_.minStep) + "), got " + str(options_.maxStep));
  baseLipschitz_ = base_.lipschitz();

  // Base volume: cell-centred samples, nearly cubic cells, volumeResolution along the longest side.
  const double longest = std::max(size.x, std::max(size.y, size.z));
  const double target = longest / options_.volumeResolution;
  const int nx = std::max(1, static_cast<int>(std::ceil(size.x / target - 1e-9)));
  const int ny = std::max(1, static_cast<int>(std::ceil(size.y / target - 1e-9)));
  const int nz = std::max(1, static_cast<int>(std::ceil(size.z / target - 1e-9)));
  const Vec3 step(size.x / nx, size.y / ny, size.z / nz);
  std::vector<std::int64_t> slabCounts(static_cast<std::size_t>(nz), 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, nz), [&](const tbb::blocked_range<int>& r) {
    for (int k = r.begin(); k != r.end(); ++k) {
      std::int64_t count = 0;
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const Vec3 p = bounds_.min + Vec3(i + 0.5, j + 0.5, k + 0.5) * step;
          if (base_(p) < 0.0) ++count;
        }
      slabCounts[static_cast<std::size_t>(k)] = count;
    }
  });
  std::int64_t total = 0;
  for (std::int64_t c : slabCounts) total += c;
  baseVolume_ = static_cast<double>(total) * step.x * step.y * step.z;
}

double ImplicitTerrain::metaballAmplitude(double radius, double volume) {
  // A plane of a signed distance through the centre moves by amplitude (1 - r/R) at distance r:
  // int_0^R 2 pi r amplitude (1 - r/R) dr = amplitude pi R^2 / 3 = volume.
  return 3.0 * volume / (std::numbers::pi * radius * radius);
}

double ImplicitTerrain::zeroSetChange(const PackedBall& ball) const {
  // Smooth occupancy clamp(0.5 - f/h, 0, 1) of the cells of a lattice of kSamples^3 across the
  // ball (exact for a plane of a signed distance, close for gently curved ground).
  constexpr int kSamples = 6;
  const double h = 2.0 * ball.radius / kSamples;
  auto occupancy = [h](double f) { return std::clamp(0.5 - f / h, 0.0, 1.0); };
  double sum = 0.0;
  for (int k = 0; k < kSamples; ++k)
    for (int j = 0; j < kSamples; ++j)
      for (int i = 0; i < kSamples; ++i) {
        const Vec3 offset = Vec3(i + 0.5, j + 0.5, k + 0.5) * h - Vec3(ball.radius);
        const double d = glm::length(offset);
        if (!(d < ball.radius)) continue;
        const double f = value(ball.center + offset);
        sum += occupancy(f - ball.amplitude * (1.0 - d / ball.radius)) - occupancy(f);
      }
  return sum * h * h * h;
}

double ImplicitTerrain::metaballKernel(const Metaball& ball, const Vec3& p) {
  const double d = glm::length(p - ball.center);
  if (!(d < ball.radius)) return 0.0;
  return metaballAmplitude(ball.radius, ball.volume) * (1.0 - d / ball.radius);
}

float ImplicitTerrain::densityFromDistance(double f, double voxelSize) {
  return static_cast<float>(std::clamp(0.5 - f / voxelSize, 0.0, 1.0));
}

std::int64_t ImplicitTerrain::cellCoordinate(double x, double origin) const {
  double c = std::floor((x - origin) / cellSize_);
  if (!(c >= double(-kCellRange))) c = double(-kCellRange);  // also catches NaN
  if (c > double(kCellRange - 1)) c = double(kCellRange - 1);
  return static_cast<std::int64_t>(c);
}

std::uint64_t ImplicitTerrain::cellKey(std::int64_t i, std::int64_t j, std::int64_t k) const {
  const auto u = [](std::int64_t c) { return static_cast<std::uint64_t>(c + kCellRange); };
  return (u(i) << 42) | (u(j) << 21) | u(k);
}

ImplicitTerrain::PackedBall ImplicitTerrain::pack(const Metaball& m) {
  const double amplitude = metaballAmplitude(m.radius, m.volume);
  return {m.center, m.radius, amplitude, std::abs(amplitude) / m.radius};
}

void ImplicitTerrain::registerBall(const PackedBall& ball) {
  const Vec3& o = bounds_.min;
  const std::int64_t i0 = cellCoordinate(ball.center.x - ball.radius, o.x), i1 = cellCoordinate(ball.center.x + ball.radius, o.x);
  const std::int64_t j0 = cellCoordinate(ball.center.y - ball.radius, o.y), j1 = cellCoordinate(ball.center.y + ball.radius, o.y);
  const std::int64_t k0 = cellCoordinate(ball.center.z - ball.radius, o.z), k1 = cellCoordinate(ball.center.z + ball.radius, o.z);
  for (std::int64_t k = k0; k <= k1; ++k)
    for (std::int64_t j = j0; j <= j1; ++j)
      for (std::int64_t i = i0; i <= i1; ++i) cells_[cellKey(i, j, k)].balls.push_back(ball);
}

void ImplicitTerrain::rebuildHash(double cellSize) {
  cellSize_ = cellSize;
  cells_.clear();
  for (const Metaball& m : metaballs_) registerBall(pack(m));
}

double ImplicitTerrain::applyChange(const Vec3& center, double radius, double volume) {
  if (!finite(center)) throw InputError("implicitTerrain.applyChange.center", "must be finite");
  if (!(radius > 0.0) || !std::isfinite(radius))
    throw InputError("implicitTerrain.applyChange.radius", "must be positive and finite, got " + str(radius));
  if (!std::isfinite(volume)) throw InputError("implicitTerrain.applyChange.volume", "must be finite, got " + str(volume));
  if (volume == 0.0) return 0.0;

  const Metaball ball{center, radius, volume};
  const double change = zeroSetChange(pack(ball));  // before the ball is in the hash
  metaballs_.push_back(ball);
  metaballVolume_ += change;
  if (cellSize_ == 0.0) {
    cellSize_ = options_.metaballCellSize > 0.0 ? options_.metaballCellSize : 2.0 * radius;
  } else if (2.0 * radius > cellSize_) {
    rebuildHash(std::max(2.0 * radius, 1.5 * cellSize_));  // includes the new ball; geometric growth
    return change;
  }
  registerBall(pack(ball));
  return change;
}

double ImplicitTerrain::value(const Vec3& p) const {
  double f = base_(p);
  if (cellSize_ == 0.0) return f;
  const Vec3& o = bounds_.min;
  const auto it = cells_.find(cellKey(cellCoordinate(p.x, o.x), cellCoordinate(p.y, o.y), cellCoordinate(p.z, o.z)));
  if (it == cells_.end()) return f;
  for (const PackedBall& b : it->second.balls) {
    const Vec3 e = p - b.center;
    const double d2 = glm::dot(e, e);
    if (d2 < b.radius * b.radius) {
      const double d = std::sqrt(d2);
      if (d < b.radius) f -= b.amplitude * (1.0 - d / b.radius);
    }
  }
  return f;
}

ImplicitTerrain::Probe ImplicitTerrain::probe(const Vec3& p, const Vec3& dir, double remaining) const {
  // The largest step considered: up to maxStep, the end of the segment and the border of p's
  // hash cell (the metaballs that can touch a step inside the cell are all listed in it).
  double reach = std::min(options_.maxStep, remaining);
  double f = base_(p);
  if (cellSize_ == 0.0) return {f, std::min(f / baseLipschitz_, reach)};
  const Vec3& o = bounds_.min;
  const std::int64_t ci[3] = {cellCoordinate(p.x, o.x), cellCoordinate(p.y, o.y), cellCoordinate(p.z, o.z)};
  for (int axis = 0; axis < 3; ++axis) {
    const double lo = o[axis] + double(ci[axis]) * cellSize_;
    if (dir[axis] > 0.0)
      reach = std::min(reach, std::max(lo + cellSize_ - p[axis], 0.0) / dir[axis]);
    else if (dir[axis] < 0.0)
      reach = std::min(reach, std::max(p[axis] - lo, 0.0) / -dir[axis]);
  }
  const auto it = cells_.find(cellKey(ci[0], ci[1], ci[2]));
  if (it == cells_.end()) return {f, std::min(f / baseLipschitz_, reach)};
  // Bound on |grad f~| within `reach` of p: the base's plus the slopes of the metaballs whose
  // ball comes closer than reach (the others are constant, zero, along the step).
  double lipschitz = baseLipschitz_;
  for (const PackedBall& b : it->second.balls) {
    const Vec3 e = p - b.center;
    const double d2 = glm::dot(e, e);
    const double near = b.radius + reach;
    if (d2 < near * near) {
      lipschitz += b.slope;
      if (d2 < b.radius * b.radius) {
        const double d = std::sqrt(d2);
        if (d < b.radius) f -= b.amplitude * (1.0 - d / b.radius);
      }
    }
  }
  return {f, std::min(f / lipschitz, reach)};
}

std::size_t ImplicitTerrain::metaballsVisited(const Vec3& p) const {
  if (cellSize_ == 0.0) return 0;
  const Vec3& o = bounds_.min;
  const auto it = cells_.find(cellKey(cellCoordinate(p.x, o.x), cellCoordinate(p.y, o.y), cellCoordinate(p.z, o.z)));
  return it == cells_.end() ? 0 : it->second.balls.size();
}

// Illinois (modified regula falsi) on f~ along a + dir t over [lo, hi], f~(lo) > 0 >= f~(hi):
// superlinear on smooth ground, never leaves the bracket. Stops when the bracket is shorter than
// surfaceTolerance or the inside end is within it of the zero set (|f| <= tolerance); returns
// the inside end.
double ImplicitTerrain::refineCrossing(const Vec3& a, const Vec3& dir, double lo, double flo, double hi, double fhi) const {
  const double tolerance = options_.surfaceTolerance;
  double fInside = fhi;  // f~(hi) itself; fhi may be halved by the Illinois rule
  int lastSide = 0;
  for (int it = 0; it < 100 && hi - lo > tolerance && -fInside > tolerance; ++it) {
    double m = hi - fhi * (hi - lo) / (fhi - flo);
    if (!(m > lo && m < hi)) m = 0.5 * (lo + hi);
    const double fm = value(a + dir * m);
    if (fm <= 0.0) {
      hi = m;
      fhi = fInside = fm;
      if (lastSide < 0) flo *= 0.5;
      lastSide = -1;
      continue;
    }
    lo = m;
    flo = fm;
    if (lastSide > 0) fhi *= 0.5;
    lastSide = 1;
    if (fm <= tolerance && m + tolerance < hi) {
      // Just outside: a tolerance further along is usually inside, which closes the bracket.
      const double m2 = m + tolerance, f2 = value(a + dir * m2);
      if (f2 <= 0.0) return m2;
      lo = m2;
      flo = f2;
    }
  }
  return hi;
}

std::optional<GroundHit> ImplicitTerrain::intersect(const Vec3& a, const Vec3& b) const {
  const Vec3 ab = b - a;
  const double length = glm::length(ab);
  const Vec3 dir = length > 0.0 ? ab / length : Vec3(0.0, 0.0, -1.0);
  if (!std::isfinite(length)) return std::nullopt;
  Probe at = probe(a, dir, length);
  if (std::isnan(at.f)) return std::nullopt;
  if (at.f <= 0.0) return GroundHit{a, normal(a), 0.0};
  if (!(length > 0.0)) return std::nullopt;

  double t = 0.0;
  for (;;) {
    // Safe step f / L, floored at minStep (thinner features may be missed).
    const double tn = std::min(t + std::max(at.safeStep, options_.minStep), length);
    const Probe next = probe(a + dir * tn, dir, length - tn);
    if (std::isnan(next.f)) return std::nullopt;
    if (next.f <= 0.0) {
      const double hi = refineCrossing(a, dir, t, at.f, tn, next.f);
      const Vec3 point = a + dir * hi;
      return GroundHit{point, normal(point), hi / length};
    }
    if (tn >= length) return std::nullopt;
    t = tn;
    at = next;
  }
}

Vec3 ImplicitTerrain::normal(const Vec3& p) const {
  const double e = options_.gradientStep;
  const Vec3 g(value(p + Vec3(e, 0, 0)) - value(p - Vec3(e, 0, 0)), value(p + Vec3(0, e, 0)) - value(p - Vec3(0, e, 0)),
               value(p + Vec3(0, 0, e)) - value(p - Vec3(0, 0, e)));
  const double n = glm::length(g);
  if (!(n > 0.0) || !std::isfinite(n)) return Vec3(0.0, 0.0, 1.0);
  return g / n;
}

double ImplicitTerrain::hardness(const Vec3& p) const { return options_.hardness ? options_.hardness(p) : 1.0; }

namespace {

void checkGeometry(const Grid3Geometry& g) {
  if (g.nx < 1 || g.ny < 1 || g.nz < 1)
    throw InputError("implicitTerrain.sample.geometry", "sizes must be >= 1, got " + std::to_string(g.nx) + " x " +
                                                            std::to_string(g.ny) + " x " + std::to_string(g.nz));
  if (!(g.voxelSize > 0.0) || !std::isfinite(g.voxelSize))
    throw InputError("implicitTerrain.sample.voxelSize", "must be positive and finite, got " + str(g.voxelSize));
  if (!finite(g.origin)) throw InputError("implicitTerrain.sample.origin", "must be finite");
}

}  // namespace

Grid3<float> ImplicitTerrain::sample(const Grid3Geometry& geometry) const {
  checkGeometry(geometry);
  Grid3<float> out(geometry);
  tbb::parallel_for(tbb::blocked_range<int>(0, geometry.ny * geometry.nz), [&](const tbb::blocked_range<int>& r) {
    for (int row = r.begin(); row != r.end(); ++row) {
      const int j = row % geometry.ny, k = row / geometry.ny;
      for (int i = 0; i < geometry.nx; ++i) out(i, j, k) = static_cast<float>(value(geometry.position(i, j, k)));
    }
  });
  return out;
}

Grid3<float> ImplicitTerrain::sampleDensity(const Grid3Geometry& geometry) const {
  Grid3<float> out = sample(geometry);
  for (float& v : out.values()) v = densityFromDistance(v, geometry.voxelSize);
  return out;
}

TerrainState ImplicitTerrain::state(const Grid3Geometry& voxels) const {
  TerrainState s;
  s.density = sampleDensity(voxels);
  return s;
}

}  // namespace Atoll::terrain
