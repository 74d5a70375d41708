#include "atoll/flow/FlowFields.h"

#include "atoll/core/CatmullRom.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"

namespace Atoll::flow {
namespace {

bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
std::string str(double v) { return std::to_string(v); }

void checkHeights(const Grid<float>& heights, const std::string& field) {
  const GridGeometry& g = heights.geometry();
  if (g.nx < 2 || g.ny < 2)
    throw InputError(field, "needs at least 2 x 2 samples, got " + std::to_string(g.nx) + " x " + std::to_string(g.ny));
  if (heights.size() != g.count()) throw InputError(field, "sample count does not match nx * ny");
  if (!(g.cellSize.x > 0.0) || !(g.cellSize.y > 0.0) || !std::isfinite(g.cellSize.x) || !std::isfinite(g.cellSize.y))
    throw InputError(field + ".cellSize", "must be positive and finite");
  if (!isFinite(g.origin)) throw InputError(field + ".origin", "must be finite");
  for (float h : heights.values())
    if (!std::isfinite(h)) throw InputError(field, "contains a non-finite height");
}

void checkGeometry3(const Grid3Geometry& g, const std::string& field, int minSize) {
  if (g.nx < minSize || g.ny < minSize || g.nz < minSize)
    throw InputError(field, "sizes must be >= " + std::to_string(minSize) + ", got " + std::to_string(g.nx) + " x " +
                                std::to_string(g.ny) + " x " + std::to_string(g.nz));
  if (!(g.voxelSize > 0.0) || !std::isfinite(g.voxelSize))
    throw InputError(field + ".voxelSize", "must be positive and finite, got " + str(g.voxelSize));
  if (!finite(g.origin)) throw InputError(field + ".origin", "must be finite");
}

// Index coordinate of x along an axis of n samples: cell i0 and fraction f, clamped to the samples.
inline void clampedAxis(double x, int n, int& i0, double& f) {
  if (n < 2) {
    i0 = 0;
    f = 0.0;
    return;
  }
  const double c = x >= 0.0 ? std::min(x, n - 1.0) : 0.0;  // NaN too: never an int from NaN
  i0 = std::min(static_cast<int>(c), n - 2);
  f = c - i0;
}

template <class T>
inline T lerp(const T& a, const T& b, double f) {
  return a + (b - a) * f;  // exact where a == b
}

// Trilinear interpolation of a dense grid at index coordinates (x, y, z), clamped to the samples.
template <class T>
inline T trilinear(const Grid3<T>& g, double x, double y, double z) {
  const Grid3Geometry& geo = g.geometry();
  int i, j, k;
  double fx, fy, fz;
  clampedAxis(x, geo.nx, i, fx);
  clampedAxis(y, geo.ny, j, fy);
  clampedAxis(z, geo.nz, k, fz);
  const std::size_t sx = geo.nx > 1 ? 1 : 0;
  const std::size_t sy = geo.ny > 1 ? std::size_t(geo.nx) : 0;
  const std::size_t sz = geo.nz > 1 ? std::size_t(geo.nx) * std::size_t(geo.ny) : 0;
  const T* p = g.data() + geo.index(i, j, k);
  const T c00 = lerp(p[0], p[sx], fx), c10 = lerp(p[sy], p[sy + sx], fx);
  const T c01 = lerp(p[sz], p[sz + sx], fx), c11 = lerp(p[sz + sy], p[sz + sy + sx], fx);
  return lerp(lerp(c00, c10, fy), lerp(c01, c11, fy), fz);
}

constexpr double kCutoffSigmas = 4.5;  // exp(-4.5^2 / 2) ~ 4e-5: zero beyond

struct Closest {
  double d2 = std::numeric_limits<double>::infinity();
  Vec3 tangent{0.0};
};

// Closest point to q (scaled space) on segment k of a curve whose points are in scaled space.
inline void closestOnSegment(const std::vector<Vec3>& pts, const std::vector<Vec3>& tangents, std::size_t k,
                             const Vec3& q, Closest& best) {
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

// ---------------------------------------------------------------------------------------------
// MeanderFlow

MeanderFlow::MeanderFlow(double wavenumber, double speed) : wavenumber_(wavenumber), speed_(speed) {
  if (!std::isfinite(wavenumber)) throw InputError("wavenumber", "must be finite, got " + str(wavenumber));
  if (!std::isfinite(speed)) throw InputError("speed", "must be finite, got " + str(speed));
}

Vec3 MeanderFlow::velocity(const Vec3& p) const { return Vec3(0.0, speed_ * std::sin(wavenumber_ * p.x), 0.0); }

// ---------------------------------------------------------------------------------------------
// StrokeFlow

FlowStroke planarStroke(const std::vector<Vec2>& points, double height, double speed, double sigma, double verticalSigma) {
  FlowStroke s;
  s.points.reserve(points.size());
  for (const Vec2& p : points) s.points.emplace_back(p.x, p.y, height);
  s.speed = speed;
  s.sigma = sigma;
  s.verticalSigma = verticalSigma;
  return s;
}

StrokeFlow::StrokeFlow(const std::vector<FlowStroke>& strokes, const Box3& region, double rasterSpacing) : region_(region) {
  if (!finite(region.min) || !finite(region.max)) throw InputError("region", "must be finite");
  if (!(region.min.x < region.max.x && region.min.y < region.max.y && region.min.z < region.max.z))
    throw InputError("region", "min must be below max on every axis");
  if (!(rasterSpacing >= 0.0) || !std::isfinite(rasterSpacing))
    throw InputError("rasterSpacing", "must be >= 0 and finite (0: automatic), got " + str(rasterSpacing));

  double narrowest = std::numeric_limits<double>::infinity(), thinnest = narrowest;
  for (std::size_t s = 0; s < strokes.size(); ++s) {
    const FlowStroke& stroke = strokes[s];
    const std::string field = "strokes[" + std::to_string(s) + "]";
    if (!std::isfinite(stroke.speed)) throw InputError(field + ".speed", "must be finite, got " + str(stroke.speed));
    if (!(stroke.sigma > 0.0) || !std::isfinite(stroke.sigma))
      throw InputError(field + ".width", "must be positive and finite, got " + str(stroke.sigma));
    if (!(stroke.verticalSigma >= 0.0) || !std::isfinite(stroke.verticalSigma))
      throw InputError(field + ".vertical_width", "must be >= 0 and finite (0: sigma), got " + str(stroke.verticalSigma));
    const double sigmaZ = stroke.verticalSigma > 0.0 ? stroke.verticalSigma : stroke.sigma;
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
    curves_.push_back(std::move(c));
    narrowest = std::min(narrowest, stroke.sigma);
    thinnest = std::min(thinnest, sigmaZ);
  }
  if (curves_.empty()) return;

  const Vec3 size = region.size();
  auto nodes = [&](double h, double hz) {
    return (std::ceil(size.x / h) + 1.0) * (std::ceil(size.y / h) + 1.0) * (std::ceil(size.z / hz) + 1.0);
  };
  double h = rasterSpacing, hz = rasterSpacing;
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
  spacing_ = h;
  verticalSpacing_ = hz;
  Grid3Geometry g;
  g.nx = static_cast<int>(std::ceil(size.x / h)) + 1;
  g.ny = static_cast<int>(std::ceil(size.y / h)) + 1;
  g.nz = static_cast<int>(std::ceil(size.z / hz)) + 1;
  g.origin = region.min;
  g.voxelSize = h;  // horizontal; node (i, j, k) is at origin + (i h, j h, k hz)
  raster_ = Grid3<Vec3>(g, Vec3(0.0));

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
          const int i0 = first(std::min(a.x, b.x) - reach, g.origin.x, g.nx), i1 = last(std::max(a.x, b.x) + reach, g.origin.x, g.nx);
          const int j0 = first(std::min(a.y, b.y) - reach, g.origin.y, g.ny), j1 = last(std::max(a.y, b.y) + reach, g.origin.y, g.ny);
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

// ---------------------------------------------------------------------------------------------
// GridFlow

GridFlow::GridFlow(Grid3<Vec3> velocities, OutsideGrid outside) : grid_(std::move(velocities)), outside_(outside) {
  checkGeometry3(grid_.geometry(), "grid", 1);
  if (grid_.size() != grid_.geometry().count()) throw InputError("grid", "value count does not match nx * ny * nz");
  for (const Vec3& v : grid_.values())
    if (!finite(v)) throw InputError("grid", "contains a non-finite velocity");
}

Vec3 GridFlow::velocity(const Vec3& p) const {
  const Grid3Geometry& g = grid_.geometry();
  const Vec3 q = (p - g.origin) / g.voxelSize;
  if (outside_ == OutsideGrid::Zero) {
    const auto out = [](double c, int n) { return n > 1 && !(c >= 0.0 && c <= n - 1.0); };
    if (out(q.x, g.nx) || out(q.y, g.ny) || out(q.z, g.nz)) return Vec3(0.0);
  }
  return trilinear(grid_, q.x, q.y, q.z);
}

// ---------------------------------------------------------------------------------------------
// TerrainWindFlow

namespace {

// A normalised Gaussian kernel of `sigma` [m] on cells of `cell` [m], truncated at 3 sigma, and
// its running sums (sums[m] = w[0] + ... + w[m - 1]).
struct GaussianKernel {
  std::vector<double> w, sums;
  int half = 0;

  GaussianKernel(double sigma, double cell) {
    const double s = sigma / cell;
    half = static_cast<int>(std::min(std::ceil(3.0 * s), 1e6));  // 1e6 taps: 16 MB at most
    w.resize(static_cast<std::size_t>(2 * half + 1));
    double total = 0.0;
    for (int t = -half; t <= half; ++t) {
      const double v = s > 0.0 ? std::exp(-0.5 * t * t / (s * s)) : (t == 0 ? 1.0 : 0.0);
      w[static_cast<std::size_t>(t + half)] = v;
      total += v;
    }
    sums.assign(w.size() + 1, 0.0);
    for (std::size_t m = 0; m < w.size(); ++m) {
      w[m] /= total;
      sums[m + 1] = sums[m] + w[m];
    }
  }

  // Smooths sample i of a line of n values read by at(k), the borders clamped: taps beyond an
  // end all read the end value, so they count once with their summed weight (the cost stays
  // within the line's length however wide the kernel).
  template <class At>
  double apply(int i, int n, const At& at) const {
    const int t0 = std::max(-half, -i), t1 = std::min(half, n - 1 - i);
    double s = 0.0;
    if (t0 > -half) s += sums[static_cast<std::size_t>(t0 + half)] * at(0);
    for (int t = t0; t <= t1; ++t) s += w[static_cast<std::size_t>(t + half)] * at(i + t);
    if (t1 < half) s += (sums.back() - sums[static_cast<std::size_t>(t1 + half + 1)]) * at(n - 1);
    return s;
  }
};

// Separable Gaussian smoothing with clamped borders.
Grid<double> gaussianSmooth(const Grid<double>& in, double sigma) {
  const GridGeometry& g = in.geometry();
  const GaussianKernel kx(sigma, g.cellSize.x), ky(sigma, g.cellSize.y);
  Grid<double> tmp(g), out(g);
  tbb::parallel_for(tbb::blocked_range<int>(0, g.ny), [&](const tbb::blocked_range<int>& rows) {
    for (int j = rows.begin(); j != rows.end(); ++j)
      for (int i = 0; i < g.nx; ++i) tmp(i, j) = kx.apply(i, g.nx, [&](int k) { return in(k, j); });
  });
  tbb::parallel_for(tbb::blocked_range<int>(0, g.ny), [&](const tbb::blocked_range<int>& rows) {
    for (int j = rows.begin(); j != rows.end(); ++j)
      for (int i = 0; i < g.nx; ++i) out(i, j) = ky.apply(j, g.ny, [&](int k) { return tmp(i, k); });
  });
  return out;
}

// Central differences inside, one-sided at the border [m/m].
Vec2 gradientAt(const Grid<double>& h, int i, int j) {
  const GridGeometry& g = h.geometry();
  const int il = std::max(i - 1, 0), ir = std::min(i + 1, g.nx - 1);
  const int jl = std::max(j - 1, 0), jr = std::min(j + 1, g.ny - 1);
  return {(h(ir, j) - h(il, j)) / ((ir - il) * g.cellSize.x), (h(i, jr) - h(i, jl)) / ((jr - jl) * g.cellSize.y)};
}

}  // namespace

TerrainWindFlow::TerrainWindFlow(const Grid<float>& heights, const TerrainWindParams& params) {
  checkHeights(heights, "heights");
  if (!isFinite(params.prevailingWind)) throw InputError("speed", "must be finite");
  if (!(params.venturi >= 0.0) || !std::isfinite(params.venturi))
    throw InputError("venturi", "must be >= 0 and finite, got " + str(params.venturi));
  if (!std::isfinite(params.referenceHeight))
    throw InputError("referenceHeight", "must be finite, got " + str(params.referenceHeight));
  if (params.scales.empty()) throw InputError("scales", "needs at least one scale");
  for (std::size_t s = 0; s < params.scales.size(); ++s) {
    const WindScale& sc = params.scales[s];
    const std::string field = "scales[" + std::to_string(s) + "]";
    if (!(sc.radius > 0.0) || !std::isfinite(sc.radius))
      throw InputError(field + ".radius", "must be positive and finite, got " + str(sc.radius));
    if (!std::isfinite(sc.weight)) throw InputError(field + ".weight", "must be finite, got " + str(sc.weight));
    if (!std::isfinite(sc.deviation)) throw InputError(field + ".deviation", "must be finite, got " + str(sc.deviation));
  }

  const GridGeometry& g = heights.geometry();
  Grid<double> h(g);
  for (std::size_t n = 0; n < h.size(); ++n) h.values()[n] = heights.values()[n];
  std::vector<Grid<double>> smoothed;
  for (const WindScale& sc : params.scales) smoothed.push_back(gaussianSmooth(h, 0.5 * sc.radius));

  const Vec2 a = params.prevailingWind;
  wind_ = Grid<Vec2>(g);
  tbb::parallel_for(tbb::blocked_range<int>(0, g.ny), [&](const tbb::blocked_range<int>& rows) {
    for (int j = rows.begin(); j != rows.end(); ++j)
      for (int i = 0; i < g.nx; ++i) {
        const Vec2 v = a * (1.0 + params.venturi * std::abs(h(i, j) - params.referenceHeight));
        const double speed = length(v);
        Vec2 w;
        for (std::size_t s = 0; s < params.scales.size(); ++s) {
          const Vec2 grad = gradientAt(smoothed[s], i, j);
          const double alpha = std::min(length(grad), 1.0);
          Vec2 perp{-grad.y, grad.x};
          if (dot(perp, a) < 0.0) perp = perp * -1.0;
          const WindScale& sc = params.scales[s];
          w += (v * (1.0 - alpha) + perp * (alpha * sc.deviation * speed)) * sc.weight;
        }
        if (params.preserveSpeed) {
          const double n = length(w);
          w = n > 0.0 ? w * (speed / n) : Vec2{};
        }
        wind_(i, j) = w;
      }
  });
}

Vec3 TerrainWindFlow::velocity(const Vec3& p) const {
  const GridGeometry& g = wind_.geometry();
  int i, j;
  double fu, fv;
  clampedAxis((p.x - g.origin.x) / g.cellSize.x, g.nx, i, fu);
  clampedAxis((p.y - g.origin.y) / g.cellSize.y, g.ny, j, fv);
  const Vec2 w = lerp(lerp(wind_(i, j), wind_(i + 1, j), fu), lerp(wind_(i, j + 1), wind_(i + 1, j + 1), fu), fv);
  return Vec3(w.x, w.y, 0.0);
}

Grid3<Vec3> TerrainWindFlow::toGrid(const Grid3Geometry& geometry) const {
  checkGeometry3(geometry, "toGrid.geometry", 1);
  Grid3<Vec3> out(geometry);
  tbb::parallel_for(tbb::blocked_range<int>(0, geometry.ny), [&](const tbb::blocked_range<int>& rows) {
    for (int j = rows.begin(); j != rows.end(); ++j)
      for (int i = 0; i < geometry.nx; ++i) {
        const Vec3 v = velocity(geometry.position(i, j, 0));
        for (int k = 0; k < geometry.nz; ++k) out(i, j, k) = v;
      }
  });
  return out;
}

// ---------------------------------------------------------------------------------------------
// StableFluids

namespace {

constexpr double kFree = std::numeric_limits<double>::quiet_NaN();

Grid3Geometry faceGeometry(const Grid3Geometry& cells, int axis) {
  Grid3Geometry g = cells;
  if (axis == 0) ++g.nx;
  if (axis == 1) ++g.ny;
  if (axis == 2) ++g.nz;
  g.origin[axis] -= 0.5 * cells.voxelSize;
  return g;
}

// The dominant horizontal axis of the inflow: 0 (X) or 1 (Y).
int inflowAxis(const Vec3& u) { return std::abs(u.x) >= std::abs(u.y) ? 0 : 1; }

}  // namespace

StableFluids::StableFluids(const StableFluidsParams& params, const GroundQuery& ground)
    : StableFluids(params, [&ground](const Vec3& p) { return ground.inside(p); }) {}

StableFluids::StableFluids(const StableFluidsParams& params, const std::function<bool(const Vec3&)>& solid) : params_(params) {
  checkGeometry3(params.grid, "grid", 2);
  if (!finite(params.inflowVelocity)) throw InputError("inflow", "must be finite");
  if (params.inflowVelocity.x == 0.0 && params.inflowVelocity.y == 0.0)
    throw InputError("inflow", "needs a non-zero horizontal component (it picks the inflow face)");
  if (params.steps < 0) throw InputError("steps", "must be >= 0, got " + std::to_string(params.steps));
  if (!(params.timeStep >= 0.0) || !std::isfinite(params.timeStep))
    throw InputError("timeStep", "must be >= 0 and finite (0: automatic), got " + str(params.timeStep));
  if (params.pressureIterations < 1)
    throw InputError("pressureIterations", "must be >= 1, got " + std::to_string(params.pressureIterations));
  if (params.finalPressureIterations < 0)
    throw InputError("finalPressureIterations", "must be >= 0, got " + std::to_string(params.finalPressureIterations));
  if (!(params.stepTolerance >= 0.0) || !std::isfinite(params.stepTolerance))
    throw InputError("stepTolerance", "must be >= 0 and finite, got " + str(params.stepTolerance));
  if (!(params.pressureTolerance >= 0.0) || !std::isfinite(params.pressureTolerance))
    throw InputError("pressureTolerance", "must be >= 0 and finite, got " + str(params.pressureTolerance));
  if (!solid) throw InputError("solid", "is empty");

  const Grid3Geometry& g = params.grid;
  dt_ = params.timeStep > 0.0 ? params.timeStep : g.voxelSize / glm::length(params.inflowVelocity);
  solid_ = Grid3<std::uint8_t>(g, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, g.ny * g.nz), [&](const tbb::blocked_range<int>& r) {
    for (int row = r.begin(); row != r.end(); ++row) {
      const int j = row % g.ny, k = row / g.ny;
      for (int i = 0; i < g.nx; ++i) solid_(i, j, k) = solid(g.position(i, j, k)) ? 1 : 0;
    }
  });
  setup();
}

void StableFluids::setup() {
  const Grid3Geometry& g = params_.grid;
  const Vec3 U = params_.inflowVelocity;
  const int axisIn = inflowAxis(U);
  // Outflow: the face opposite the inflow, 0 = min side, 1 = max side of axisIn.
  const int outflowSide = U[axisIn] > 0.0 ? 1 : 0;
  const int n[3] = {g.nx, g.ny, g.nz};
  Grid3<double>* fixed[3] = {&fixedU_, &fixedV_, &fixedW_};
  Grid3<double>* comp[3] = {&u_, &v_, &w_};
  for (int a = 0; a < 3; ++a) {
    const Grid3Geometry fg = faceGeometry(g, a);
    *fixed[a] = Grid3<double>(fg, kFree);
    *comp[a] = Grid3<double>(fg, U[a]);
    Grid3<double>& fx = *fixed[a];
    tbb::parallel_for(tbb::blocked_range<int>(0, fg.nz), [&](const tbb::blocked_range<int>& r) {
      for (int k = r.begin(); k != r.end(); ++k)
        for (int j = 0; j < fg.ny; ++j)
          for (int i = 0; i < fg.nx; ++i) {
            int c[3] = {i, j, k};
            const int f = c[a];
            bool solidSide = false;
            if (f >= 1) {  // cell before the face
              int b[3] = {i, j, k};
              --b[a];
              solidSide |= solid_(b[0], b[1], b[2]) != 0;
            }
            if (f <= n[a] - 1) solidSide |= solid_(i, j, k) != 0;  // cell after the face
            double value = kFree;
            if (solidSide) value = 0.0;
            else if (f == 0 || f == n[a]) {
              const bool outflow = a == axisIn && (f == 0 ? 0 : 1) == outflowSide;
              if (!outflow) value = U[a];
            }
            fx(i, j, k) = value;
          }
    });
  }

  // Pressure operator of the fine level: weight 1 between fluid cells across a free face, and
  // the zero-pressure ghosts beyond the outflow in the diagonal.
  levels_.clear();
  levels_.push_back(PressureLevel::sized(g.nx, g.ny, g.nz));
  PressureLevel& fine = levels_.front();
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        if (solid_(i, j, k)) continue;
        const std::size_t at = fine.index(i, j, k);
        const int c[3] = {i, j, k};
        std::vector<double>* weight[3] = {&fine.wx, &fine.wy, &fine.wz};
        for (int a = 0; a < 3; ++a)
          for (int side = 0; side < 2; ++side) {
            int f[3] = {i, j, k};
            f[a] += side;  // face index: c on the min side, c + 1 on the max side
            if (!std::isnan((*fixed[a])(f[0], f[1], f[2]))) continue;
            fine.diag[at] += 1.0;
            if (side == 1 && c[a] + 1 < n[a]) (*weight[a])[at] = 1.0;
          }
      }
  fine.finish();
  while (levels_.back().coarsenable()) {
    PressureLevel coarser = levels_.back().coarsen();
    levels_.push_back(std::move(coarser));
  }
  stepPressure_.assign(levels_.front().diag.size(), 0.0);
  enforceFixedFaces();
}

void StableFluids::enforceFixedFaces() {
  Grid3<double>* comp[3] = {&u_, &v_, &w_};
  const Grid3<double>* fixed[3] = {&fixedU_, &fixedV_, &fixedW_};
  for (int a = 0; a < 3; ++a) {
    std::vector<double>& values = comp[a]->values();
    const std::vector<double>& f = fixed[a]->values();
    for (std::size_t n = 0; n < values.size(); ++n)
      if (!std::isnan(f[n])) values[n] = f[n];
  }
}

// ---- pressure levels: padded 7-point operators, multigrid-preconditioned conjugate gradients ----

namespace {

constexpr double kJacobiWeight = 0.8;  // damped Jacobi: smooths the high frequencies of a 7-point Laplacian
constexpr int kSmoothingSweeps = 2;    // before and after the coarse correction
constexpr int kCoarsestSweeps = 40;    // on the coarsest level (a few dozen cells)
constexpr std::size_t kCoarsestCells = 64;

// Runs f(j, k) for every row (j, k) of a grid, in parallel; each row is written by one task.
// Small grids (coarse levels) run serially: the same results, without the scheduling cost.
template <class F>
void forRows(int nx, int ny, int nz, const F& f) {
  if (std::size_t(nx) * std::size_t(ny) * std::size_t(nz) < 8192) {
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j) f(j, k);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<int>(0, ny * nz), [&](const tbb::blocked_range<int>& r) {
    for (int row = r.begin(); row != r.end(); ++row) f(row % ny, row / ny);
  });
}

}  // namespace

StableFluids::PressureLevel StableFluids::PressureLevel::sized(int nx, int ny, int nz) {
  PressureLevel l;
  l.nx = nx;
  l.ny = ny;
  l.nz = nz;
  l.px = std::size_t(nx) + 2;
  l.pxy = l.px * (std::size_t(ny) + 2);
  const std::size_t count = l.pxy * (std::size_t(nz) + 2);
  for (std::vector<double>* v : {&l.diag, &l.invDiag, &l.wx, &l.wy, &l.wz, &l.x, &l.b, &l.scratch}) v->assign(count, 0.0);
  return l;
}

void StableFluids::PressureLevel::finish() {
  for (std::size_t n = 0; n < diag.size(); ++n) invDiag[n] = diag[n] > 0.0 ? 1.0 / diag[n] : 0.0;
}

bool StableFluids::PressureLevel::coarsenable() const {
  return std::size_t(nx) * std::size_t(ny) * std::size_t(nz) > kCoarsestCells && (nx > 1 || ny > 1 || nz > 1);
}

// Aggregates of 2 x 2 x 2 cells (1 along an axis of size 1); the coarse operator is half the
// Galerkin product P^T A P with piecewise-constant P, which matches the rediscretised Laplacian
// on twice the spacing and stays symmetric and diagonally dominant.
StableFluids::PressureLevel StableFluids::PressureLevel::coarsen() const {
  const int fx = nx > 1 ? 2 : 1, fy = ny > 1 ? 2 : 1, fz = nz > 1 ? 2 : 1;
  PressureLevel c = sized((nx + fx - 1) / fx, (ny + fy - 1) / fy, (nz + fz - 1) / fz);
  c.factor[0] = fx;
  c.factor[1] = fy;
  c.factor[2] = fz;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::size_t n = index(i, j, k);
        if (diag[n] == 0.0) continue;
        const std::size_t C = c.index(i / fx, j / fy, k / fz);
        c.diag[C] += 0.5 * diag[n];
        const double w[3] = {wx[n], wy[n], wz[n]};
        const int to[3][3] = {{i + 1, j, k}, {i, j + 1, k}, {i, j, k + 1}};
        std::vector<double>* cw[3] = {&c.wx, &c.wy, &c.wz};
        for (int a = 0; a < 3; ++a) {
          if (w[a] == 0.0) continue;
          const std::size_t G = c.index(to[a][0] / fx, to[a][1] / fy, to[a][2] / fz);
          if (G == C) c.diag[C] -= w[a];  // inside the aggregate: 0.5 (w + w) off its diagonal
          else (*cw[a])[C] += 0.5 * w[a];
        }
      }
  c.finish();
  return c;
}

void StableFluids::PressureLevel::apply(const std::vector<double>& in, std::vector<double>& out) const {
  const double* X = in.data();
  forRows(nx, ny, nz, [&](int j, int k) {
    for (std::size_t n = index(0, j, k), e = n + std::size_t(nx); n < e; ++n)
      out[n] = diag[n] * X[n] - (wx[n] * X[n + 1] + wx[n - 1] * X[n - 1] + wy[n] * X[n + px] + wy[n - px] * X[n - px] +
                                 wz[n] * X[n + pxy] + wz[n - pxy] * X[n - pxy]);
  });
}

// scratch = b - A x on the active cells, 0 elsewhere (ghosts included).
void StableFluids::PressureLevel::residual() {
  const double* X = x.data();
  forRows(nx, ny, nz, [&](int j, int k) {
    for (std::size_t n = index(0, j, k), e = n + std::size_t(nx); n < e; ++n) {
      const double ax = diag[n] * X[n] - (wx[n] * X[n + 1] + wx[n - 1] * X[n - 1] + wy[n] * X[n + px] + wy[n - px] * X[n - px] +
                                          wz[n] * X[n + pxy] + wz[n - pxy] * X[n - pxy]);
      scratch[n] = diag[n] > 0.0 ? b[n] - ax : 0.0;
    }
  });
}

// One damped Jacobi sweep on A x = b: x <- x + w D^-1 (b - A x), through `scratch`.
void StableFluids::PressureLevel::jacobi() {
  const double* X = x.data();
  forRows(nx, ny, nz, [&](int j, int k) {
    for (std::size_t n = index(0, j, k), e = n + std::size_t(nx); n < e; ++n) {
      const double ax = diag[n] * X[n] - (wx[n] * X[n + 1] + wx[n - 1] * X[n - 1] + wy[n] * X[n + px] + wy[n - px] * X[n - px] +
                                          wz[n] * X[n + pxy] + wz[n - pxy] * X[n - pxy]);
      scratch[n] = X[n] + kJacobiWeight * invDiag[n] * (b[n] - ax);
    }
  });
  x.swap(scratch);
}

// x_0 = V-cycle(b_0): a symmetric positive definite approximation of A^-1 (the same damped
// Jacobi sweeps before and after, restriction = transpose of the piecewise-constant prolongation).
void StableFluids::vcycle(std::size_t l) {
  PressureLevel& L = levels_[l];
  std::fill(L.x.begin(), L.x.end(), 0.0);
  const bool coarsest = l + 1 == levels_.size();
  const int sweeps = coarsest ? kCoarsestSweeps : kSmoothingSweeps;
  for (int s = 0; s < sweeps; ++s) L.jacobi();
  if (coarsest) return;
  PressureLevel& C = levels_[l + 1];
  L.residual();
  // Restriction: each coarse cell sums its children, in a fixed order. Factors are 1 or 2.
  const int fx = C.factor[0], fy = C.factor[1], fz = C.factor[2];
  const int shiftX = fx - 1, shiftY = fy - 1, shiftZ = fz - 1;
  forRows(C.nx, C.ny, C.nz, [&](int J, int K) {
    for (int I = 0; I < C.nx; ++I) {
      double sum = 0.0;
      for (int dk = 0; dk < fz; ++dk)
        for (int dj = 0; dj < fy; ++dj)
          for (int di = 0; di < fx; ++di) {
            const int i = I * fx + di, j = J * fy + dj, k = K * fz + dk;
            if (i < L.nx && j < L.ny && k < L.nz) sum += L.scratch[L.index(i, j, k)];
          }
      const std::size_t N = C.index(I, J, K);
      C.b[N] = C.diag[N] > 0.0 ? sum : 0.0;
    }
  });
  vcycle(l + 1);
  forRows(L.nx, L.ny, L.nz, [&](int j, int k) {
    const double* coarse = C.x.data() + C.index(0, j >> shiftY, k >> shiftZ);
    const std::size_t row = L.index(0, j, k);
    for (int i = 0; i < L.nx; ++i)
      if (L.diag[row + i] > 0.0) L.x[row + i] += coarse[i >> shiftX];
  });
  for (int s = 0; s < sweeps; ++s) L.jacobi();
}

void StableFluids::project(int iterations) {
  if (iterations < 0) throw InputError("project.iterations", "must be >= 0, got " + std::to_string(iterations));
  std::vector<double> pressure(levels_.front().diag.size(), 0.0);
  solvePressure(iterations, params_.pressureTolerance, pressure);
}

void StableFluids::solvePressure(int iterations, double relativeTolerance, std::vector<double>& pressure) {
  PressureLevel& F = levels_.front();
  const int nx = F.nx, ny = F.ny, nz = F.nz;
  const std::size_t count = F.diag.size();
  std::vector<double>& r = solverScratch_[0];
  std::vector<double>& d = solverScratch_[1];
  std::vector<double>& q = solverScratch_[2];
  std::vector<double>& z = solverScratch_[3];
  std::vector<double>& partial = solverScratch_[4];
  for (int v = 0; v < 4; ++v) solverScratch_[v].assign(count, 0.0);
  partial.assign(std::size_t(ny) * std::size_t(nz), 0.0);
  lastIterations_ = 0;
  // Sum over the rows of f(first, last) [per-row partial sums added in row order]: deterministic.
  auto rowSum = [&](const auto& f) {
    forRows(nx, ny, nz, [&](int j, int k) {
      const std::size_t n = F.index(0, j, k);
      partial[std::size_t(k) * ny + j] = f(n, n + std::size_t(nx));
    });
    double sum = 0.0;
    for (double v : partial) sum += v;
    return sum;
  };
  auto maxAbs = [&](const std::vector<double>& v) {
    forRows(nx, ny, nz, [&](int j, int k) {
      double m = 0.0;
      for (std::size_t n = F.index(0, j, k), e = n + std::size_t(nx); n < e; ++n) m = std::max(m, std::abs(v[n]));
      partial[std::size_t(k) * ny + j] = m;
    });
    double m = 0.0;
    for (double v2 : partial) m = std::max(m, v2);
    return m;
  };

  // System A p = -b, b the net outflow of each fluid cell [m/s] (divergence times the voxel
  // size); after u -= grad p the net outflow is -r, r = -b - A p the residual.
  F.apply(pressure, q);
  forRows(nx, ny, nz, [&](int j, int k) {
    for (int i = 0; i < nx; ++i) {
      const std::size_t n = F.index(i, j, k);
      if (F.diag[n] == 0.0) {
        pressure[n] = 0.0;
        continue;
      }
      const double b = (u_(i + 1, j, k) - u_(i, j, k)) + (v_(i, j + 1, k) - v_(i, j, k)) + (w_(i, j, k + 1) - w_(i, j, k));
      r[n] = -b - q[n];
    }
  });
  const double tolerance = relativeTolerance * glm::length(params_.inflowVelocity);
  auto precondition = [&] {
    F.b = r;
    vcycle(0);
    z = F.x;
  };
  if (iterations > 0 && maxAbs(r) > tolerance) {
    precondition();
    d = z;
    double rz = rowSum([&](std::size_t n, std::size_t e) {
      double s = 0.0;
      for (; n < e; ++n) s += r[n] * z[n];
      return s;
    });
    for (int it = 0; it < iterations && rz > 0.0; ++it) {
      lastIterations_ = it + 1;
      F.apply(d, q);
      const double dq = rowSum([&](std::size_t n, std::size_t e) {
        double s = 0.0;
        for (; n < e; ++n) s += d[n] * q[n];
        return s;
      });
      if (!(dq > 0.0)) break;
      const double alpha = rz / dq;
      forRows(nx, ny, nz, [&](int j, int k) {
        for (std::size_t n = F.index(0, j, k), e = n + std::size_t(nx); n < e; ++n) {
          pressure[n] += alpha * d[n];
          r[n] -= alpha * q[n];
        }
      });
      if (maxAbs(r) <= tolerance) break;
      precondition();
      const double rzNew = rowSum([&](std::size_t n, std::size_t e) {
        double s = 0.0;
        for (; n < e; ++n) s += r[n] * z[n];
        return s;
      });
      const double beta = rzNew / rz;
      rz = rzNew;
      forRows(nx, ny, nz, [&](int j, int k) {
        for (std::size_t n = F.index(0, j, k), e = n + std::size_t(nx); n < e; ++n) d[n] = z[n] + beta * d[n];
      });
    }
  }

  // Subtract the pressure gradient on the free faces; the ghosts beyond the outflow hold 0.
  Grid3<double>* comp[3] = {&u_, &v_, &w_};
  const Grid3<double>* fixed[3] = {&fixedU_, &fixedV_, &fixedW_};
  for (int a = 0; a < 3; ++a) {
    Grid3<double>& c = *comp[a];
    const Grid3<double>& f = *fixed[a];
    const Grid3Geometry& fg = c.geometry();
    const std::size_t back = a == 0 ? 1 : a == 1 ? F.px : F.pxy;
    forRows(fg.nx, fg.ny, fg.nz, [&](int j, int k) {
      for (int i = 0; i < fg.nx; ++i) {
        if (!std::isnan(f(i, j, k))) continue;
        const std::size_t n = F.index(i, j, k);  // the cell after the face (a ghost past the max side)
        c(i, j, k) -= pressure[n] - pressure[n - back];
      }
    });
  }
}

namespace {

// Semi-Lagrangian advection of the faces normal to axis A: out = old_A at (face - v dt / h),
// with v at the face from its own component and the four nearest faces of each other one.
template <int A>
void advectFaces(const Grid3<double>* old[3], Grid3<double>& out, const Grid3<double>& fixed, const int cells[3], double dtOverH) {
  const Grid3Geometry& fg = out.geometry();
  const Grid3<double>& own = *old[A];
  tbb::parallel_for(tbb::blocked_range<int>(0, fg.ny * fg.nz), [&](const tbb::blocked_range<int>& r) {
    for (int row = r.begin(); row != r.end(); ++row) {
      const int j = row % fg.ny, k = row / fg.ny;
      for (int i = 0; i < fg.nx; ++i) {
        if (!std::isnan(fixed(i, j, k))) continue;
        const int idx[3] = {i, j, k};
        Vec3 vel(0.0);
        vel[A] = own(i, j, k);
        for (int b = 0; b < 3; ++b) {
          if (b == A) continue;
          int lo[3] = {i, j, k}, hi[3] = {i, j, k};
          lo[A] = std::max(idx[A] - 1, 0);           // the cell before the face
          hi[A] = std::min(idx[A], cells[A] - 1);    // the cell after it
          const Grid3<double>& o = *old[b];
          const double lo0 = o(lo[0], lo[1], lo[2]), hi0 = o(hi[0], hi[1], hi[2]);
          ++lo[b];
          ++hi[b];
          vel[b] = 0.25 * (lo0 + o(lo[0], lo[1], lo[2]) + hi0 + o(hi[0], hi[1], hi[2]));
        }
        const Vec3 from = Vec3(i, j, k) - vel * dtOverH;
        out(i, j, k) = trilinear(own, from.x, from.y, from.z);
      }
    }
  });
}

}  // namespace

void StableFluids::advect() {
  oldU_ = u_;  // copies into buffers of the same size: no allocation after the first step
  oldV_ = v_;
  oldW_ = w_;
  const Grid3<double>* old[3] = {&oldU_, &oldV_, &oldW_};
  const int cells[3] = {params_.grid.nx, params_.grid.ny, params_.grid.nz};
  const double dtOverH = dt_ / params_.grid.voxelSize;
  advectFaces<0>(old, u_, fixedU_, cells, dtOverH);
  advectFaces<1>(old, v_, fixedV_, cells, dtOverH);
  advectFaces<2>(old, w_, fixedW_, cells, dtOverH);
}

void StableFluids::step() {
  advect();
  // Warm start: in a quasi-steady flow each step's advection leaves about the same divergence,
  // so the previous step's pressure is a close first guess.
  solvePressure(params_.pressureIterations, params_.stepTolerance, stepPressure_);
}

Grid3<Vec3> StableFluids::run() {
  project(params_.pressureIterations);
  for (int s = 0; s < params_.steps; ++s) step();
  project(params_.finalPressureIterations);
  return velocityGrid();
}

Grid3<Vec3> StableFluids::velocityGrid() const {
  const Grid3Geometry& g = params_.grid;
  Grid3<Vec3> out(g, Vec3(0.0));
  tbb::parallel_for(tbb::blocked_range<int>(0, g.ny * g.nz), [&](const tbb::blocked_range<int>& r) {
    for (int row = r.begin(); row != r.end(); ++row) {
      const int j = row % g.ny, k = row / g.ny;
      for (int i = 0; i < g.nx; ++i)
        if (!solid_(i, j, k))
          out(i, j, k) = Vec3(0.5 * (u_(i, j, k) + u_(i + 1, j, k)), 0.5 * (v_(i, j, k) + v_(i, j + 1, k)),
                              0.5 * (w_(i, j, k) + w_(i, j, k + 1)));
    }
  });
  return out;
}

Grid3<Vec3> solveStableFluids(const StableFluidsParams& params, const std::function<bool(const Vec3&)>& solid) {
  StableFluids solver(params, solid);
  return solver.run();
}

}  // namespace Atoll::flow
