#include "atoll/flow/TerrainWind.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "FlowGrid.h"
#include "atoll/core/Error.h"

namespace Atoll::flow {
namespace {

using detail::checkGeometry3;
using detail::clampedAxis;
using detail::lerp;
using detail::str;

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
// Both passes add each sample's taps in the order GaussianKernel::apply does (the clamped border
// first, the taps from -half to half, the far border last), so the result is the same to the
// bit; they run tap by tap over whole runs of contiguous samples, which vectorises.
Grid<double> gaussianSmooth(const Grid<double>& in, double sigma) {
  const GridGeometry& g = in.geometry();
  const GaussianKernel kx(sigma, g.cellSize.x), ky(sigma, g.cellSize.y);
  Grid<double> tmp(g, 0.0), out(g, 0.0);
  const int nx = g.nx, ny = g.ny;
  tbb::parallel_for(tbb::blocked_range<int>(0, ny), [&](const tbb::blocked_range<int>& rows) {
    for (int j = rows.begin(); j != rows.end(); ++j) {
      const double* line = &in(0, j);
      double* o = &tmp(0, j);
      // Samples whose kernel stays inside the line: every tap, no border term.
      const int lo = std::min(kx.half, nx), hi = std::max(lo, nx - kx.half);
      for (int t = -kx.half; t <= kx.half; ++t) {
        const double w = kx.w[static_cast<std::size_t>(t + kx.half)];
        for (int i = lo; i < hi; ++i) o[i] += w * line[i + t];
      }
      for (int i = 0; i < nx; ++i) {
        if (i < lo || i >= hi) o[i] = kx.apply(i, nx, [&](int k) { return line[k]; });
      }
    }
  });
  tbb::parallel_for(tbb::blocked_range<int>(0, ny), [&](const tbb::blocked_range<int>& rows) {
    for (int j = rows.begin(); j != rows.end(); ++j) {
      double* o = &out(0, j);
      const int t0 = std::max(-ky.half, -j), t1 = std::min(ky.half, ny - 1 - j);
      auto add = [&](double w, const double* line) {
        for (int i = 0; i < nx; ++i) o[i] += w * line[i];
      };
      if (t0 > -ky.half) add(ky.sums[static_cast<std::size_t>(t0 + ky.half)], &tmp(0, 0));
      for (int t = t0; t <= t1; ++t) add(ky.w[static_cast<std::size_t>(t + ky.half)], &tmp(0, j + t));
      if (t1 < ky.half) add(ky.sums.back() - ky.sums[static_cast<std::size_t>(t1 + ky.half + 1)], &tmp(0, ny - 1));
    }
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

}  // namespace Atoll::flow
