#include "atoll/ecosystem/MaterialTransport.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "atoll/core/Error.h"

namespace Atoll::ecosystem {
namespace {

// A step may exceed the stable limit by this share (rounding of duration / steps).
constexpr double kStepSlack = 1e-9;
// The largest over-relaxation factor of the steady-state solver.
constexpr double kMaxOverRelaxation = 1.9;

std::string sizeText(int nx, int ny) { return std::to_string(nx) + " x " + std::to_string(ny); }

void checkGeometry(const GridGeometry& g, std::size_t count, const std::string& field) {
  if (g.nx < 0 || g.ny < 0) throw InputError(field, "has a negative size " + sizeText(g.nx, g.ny));
  if (count != g.count()) throw InputError(field, "sample count does not match nx * ny");
  if (!(g.cellSize.x > 0.0) || !(g.cellSize.y > 0.0) || !std::isfinite(g.cellSize.x) || !std::isfinite(g.cellSize.y))
    throw InputError(field + ".cellSize", "must be positive and finite");
  if (!isFinite(g.origin)) throw InputError(field + ".origin", "must be finite");
}

template <class T>
void checkSameSize(const GridGeometry& reference, const Grid<T>& grid, const std::string& field) {
  if (grid.nx() != reference.nx || grid.ny() != reference.ny || grid.size() != reference.count())
    throw InputError(field,
                     "has " + sizeText(grid.nx(), grid.ny()) + " samples, expected " + sizeText(reference.nx, reference.ny));
}

void checkFinite(double value, const std::string& field) {
  if (!std::isfinite(value)) throw InputError(field, "must be finite, got " + valueText(value));
}

void checkMaterial(const MaterialProperties& m) {
  checkFinite(m.mass, "mass");
  checkFinite(m.fluidFactor, "fluidFactor");
  checkFinite(m.diffusion, "diffusion");
  if (m.diffusion < 0.0) throw InputError("diffusion", "must be >= 0, got " + valueText(m.diffusion));
  checkFinite(m.decay, "decay");
  if (!(m.decay > 0.0)) throw InputError("decay", "must be > 0 (no steady state without decay), got " + valueText(m.decay));
}

void checkWarp(const Grid<Vec2>& warp) {
  for (const Vec2& v : warp.values())
    if (!isFinite(v)) throw InputError("warp", "contains a non-finite velocity");
}

// 1 / dt_max: the positivity limit of the file comment, given the largest |Φx|/dx + |Φy|/dy.
double inverseStableStep(const GridGeometry& g, double courantRate, const MaterialProperties& m) {
  const double dx = g.cellSize.x, dy = g.cellSize.y;
  return 2.0 * m.diffusion * (1.0 / (dx * dx) + 1.0 / (dy * dy)) + courantRate + m.decay;
}

double maxCourantRate(const GridGeometry& g, const Grid<Vec2>& warp) {
  double rate = 0.0;
  for (const Vec2& v : warp.values()) rate = std::max(rate, std::abs(v.x) / g.cellSize.x + std::abs(v.y) / g.cellSize.y);
  return rate;
}

// The explicit Euler scheme on one grid, every coefficient computed once. The field lives in
// two buffers with a ring of zero samples around it (the empty outside), so one stencil serves
// every cell; the ring is never written.
class EulerScheme {
 public:
  EulerScheme(const Grid<double>& field, const Grid<double>& source, const Grid<Vec2>& warp, const MaterialProperties& m,
              double dt)
      : nx_(field.nx()),
        ny_(field.ny()),
        stride_(static_cast<std::ptrdiff_t>(nx_) + 2),
        dt_(dt),
        current_(static_cast<std::size_t>(stride_) * static_cast<std::size_t>(ny_ + 2), 0.0),
        next_(current_.size(), 0.0),
        courantX_(field.size()),
        courantY_(field.size()),
        sourceStep_(field.size()),
        rowChange_(static_cast<std::size_t>(ny_)),
        rowPeak_(static_cast<std::size_t>(ny_)) {
    const GridGeometry& g = field.geometry();
    diffusionX_ = m.diffusion * dt / (g.cellSize.x * g.cellSize.x);
    diffusionY_ = m.diffusion * dt / (g.cellSize.y * g.cellSize.y);
    centre_ = 1.0 - 2.0 * diffusionX_ - 2.0 * diffusionY_ - m.decay * dt;
    for (std::size_t q = 0; q < field.size(); ++q) {
      courantX_[q] = warp.values()[q].x * dt / g.cellSize.x;
      courantY_[q] = warp.values()[q].y * dt / g.cellSize.y;
      sourceStep_[q] = source.values()[q] * dt;
    }
    for (int j = 0; j < ny_; ++j)
      std::copy_n(field.data() + static_cast<std::ptrdiff_t>(j) * nx_, nx_, current_.data() + interior(j));
  }

  // One Euler step; returns max|dM/dt| and sets `peak` to max M before the step.
  double step(double& peak) {
    tbb::parallel_for(tbb::blocked_range<int>(0, ny_, 8), [this](const tbb::blocked_range<int>& rows) {
      for (int j = rows.begin(); j != rows.end(); ++j) stepRow(j);
    });
    current_.swap(next_);
    return rowsRate(peak);
  }

  // The rate max|dM/dt| that one step would make from the field as it is, and `peak` = max M,
  // without stepping (the steady-state criterion of the file comment).
  double rate(double& peak) {
    tbb::parallel_for(tbb::blocked_range<int>(0, ny_, 8), [this](const tbb::blocked_range<int>& rows) {
      for (int j = rows.begin(); j != rows.end(); ++j) rateRow(j);
    });
    return rowsRate(peak);
  }

  // One red-black sweep of projected successive over-relaxation on the steady state, the fixed
  // point M = step(M): every cell of one colour set to max(0, M + omega (M_gs - M)), M_gs the value
  // that solves its own equation given its neighbours (all of the other colour), then the other
  // colour. Each half sweep reads only the colour it does not write: the same bits for any threads.
  void relax(double omega) {
    for (int colour = 0; colour < 2; ++colour) {
      tbb::parallel_for(tbb::blocked_range<int>(0, ny_, 8), [this, colour, omega](const tbb::blocked_range<int>& rows) {
        for (int j = rows.begin(); j != rows.end(); ++j) relaxRow(j, colour, omega);
      });
    }
  }

  // The Jacobi iteration's contraction bound: max over cells of (what the neighbours weigh) /
  // (what the cell weighs) = 1 - k dt / a, a the cell's own weight (relaxRow).
  double jacobiBound() const {
    double bound = 0.0;
    for (std::size_t q = 0; q < courantX_.size(); ++q) {
      const double a = 1.0 - centre_ + std::abs(courantX_[q]) + std::abs(courantY_[q]);
      bound = std::max(bound, 1.0 - (1.0 - centre_ - 2.0 * diffusionX_ - 2.0 * diffusionY_) / a);
    }
    return bound;
  }

  void copyTo(Grid<double>& field) const {
    for (int j = 0; j < ny_; ++j)
      std::copy_n(current_.data() + interior(j), nx_, field.data() + static_cast<std::ptrdiff_t>(j) * nx_);
  }

 private:
  std::ptrdiff_t interior(int j) const { return (static_cast<std::ptrdiff_t>(j) + 1) * stride_ + 1; }

  void stepRow(int j) {
    const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(j) * nx_;
    stepLine(current_.data() + interior(j), next_.data() + interior(j), courantX_.data() + row, courantY_.data() + row,
             sourceStep_.data() + row, rowChange_[static_cast<std::size_t>(j)], rowPeak_[static_cast<std::size_t>(j)]);
  }

  // max|dM/dt| over the rows' changes, and `peak` = the largest of their peaks.
  double rowsRate(double& peak) const {
    double change = 0.0;
    peak = 0.0;
    for (int j = 0; j < ny_; ++j) {
      change = std::max(change, rowChange_[static_cast<std::size_t>(j)]);
      peak = std::max(peak, rowPeak_[static_cast<std::size_t>(j)]);
    }
    return change / dt_;
  }

  void rateRow(int j) {
    const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(j) * nx_;
    stepLine<false>(current_.data() + interior(j), nullptr, courantX_.data() + row, courantY_.data() + row,
                    sourceStep_.data() + row, rowChange_[static_cast<std::size_t>(j)], rowPeak_[static_cast<std::size_t>(j)]);
  }

  void relaxRow(int j, int colour, double omega) {
    const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(j) * nx_;
    double* m = current_.data() + interior(j);
    const double *cx = courantX_.data() + row, *cy = courantY_.data() + row, *s = sourceStep_.data() + row;
    const std::ptrdiff_t up = stride_;
    const double own = 1.0 - centre_, dX = diffusionX_, dY = diffusionY_;
    for (int i = (j + colour) & 1; i < nx_; i += 2) {
      const double ax = cx[i], ay = cy[i];
      const double bx = std::abs(ax), by = std::abs(ay);
      const double neighbours = m[i - 1] * (dX + 0.5 * (bx + ax)) + m[i + 1] * (dX + 0.5 * (bx - ax)) +
                                m[i - up] * (dY + 0.5 * (by + ay)) + m[i + up] * (dY + 0.5 * (by - ay)) + s[i];
      const double solved = neighbours / (own + bx + by);
      const double v = m[i] + omega * (solved - m[i]);
      m[i] = v > 0.0 ? v : 0.0;
    }
  }

  // One row of cells: plain locals and unaliased pointers, so that the compiler vectorises it.
  // Write false: only the row's change and peak (the rate of a step not taken; `out` unused).
  template <bool Write = true>
  void stepLine(const double* __restrict m, double* __restrict out, const double* __restrict cx, const double* __restrict cy,
                const double* __restrict s, double& rowChange, double& rowPeak) const {
    const int n = nx_;
    const std::ptrdiff_t up = stride_;
    const double centre = centre_, dX = diffusionX_, dY = diffusionY_;
    // Branch-free so that the loop vectorises: max(a, 0) = (a + |a|) / 2 (exact), and the maxima
    // of non-negative doubles are taken on their bit patterns, which order as the values do.
    std::int64_t change = 0, peak = 0;
    for (int i = 0; i < n; ++i) {
      const double ax = cx[i], ay = cy[i], here = m[i];
      const double bx = std::abs(ax), by = std::abs(ay);
      // Upwind: the neighbour the warp comes from weighs the Courant number; D adds both.
      double v = here * (centre - bx - by) + m[i - 1] * (dX + 0.5 * (bx + ax)) + m[i + 1] * (dX + 0.5 * (bx - ax)) +
                 m[i - up] * (dY + 0.5 * (by + ay)) + m[i + up] * (dY + 0.5 * (by - ay)) + s[i];
      v = 0.5 * (v + std::abs(v));  // absorption takes only what is there
      if constexpr (Write) out[i] = v;
      const std::int64_t d = std::bit_cast<std::int64_t>(std::abs(v - here)), h = std::bit_cast<std::int64_t>(here);
      change = change > d ? change : d;
      peak = peak > h ? peak : h;
    }
    rowChange = std::bit_cast<double>(change);
    rowPeak = std::bit_cast<double>(peak);
  }

  int nx_, ny_;
  std::ptrdiff_t stride_;
  double dt_;
  double diffusionX_ = 0.0, diffusionY_ = 0.0, centre_ = 0.0;
  std::vector<double> current_, next_;
  std::vector<double> courantX_, courantY_, sourceStep_;
  std::vector<double> rowChange_, rowPeak_;
};

// Checks the inputs of a run and returns the stable limit of the step [s].
double checkRun(const Grid<double>& field, const Grid<double>& source, const Grid<Vec2>& warp, const MaterialProperties& m) {
  checkMaterial(m);
  const GridGeometry& g = field.geometry();
  checkGeometry(g, field.size(), "field");
  checkSameSize(g, source, "source");
  checkSameSize(g, warp, "warp");
  for (double v : field.values()) {
    if (!std::isfinite(v)) throw InputError("field", "contains a non-finite value");
    if (v < 0.0) throw InputError("field", "must be >= 0 everywhere, got " + valueText(v));
  }
  for (double v : source.values())
    if (!std::isfinite(v)) throw InputError("source", "contains a non-finite rate");
  checkWarp(warp);
  return 1.0 / inverseStableStep(g, maxCourantRate(g, warp), m);
}

double chooseStep(double requested, double limit) {
  checkFinite(requested, "timeStep");
  if (requested < 0.0) throw InputError("timeStep", "must be >= 0, got " + valueText(requested));
  if (requested == 0.0) return 0.9 * limit;
  if (requested > limit * (1.0 + kStepSlack))
    throw InputError("timeStep", "is " + valueText(requested) + " s, above the stable limit " + valueText(limit) + " s");
  return requested;
}

bool isSteady(double rate, double peak, double decay, double tolerance) { return rate <= tolerance * decay * peak; }

// Normalised 1D Gaussian weights on the lattice origin + t * cell, t in [first, first + size).
struct LatticeGaussian {
  int first = 0;
  std::vector<double> weights;

  LatticeGaussian(double centre, double origin, double cell, double sigma) {
    const double reach = std::max(4.0 * sigma, cell);
    const double lo = std::floor((centre - reach - origin) / cell), hi = std::ceil((centre + reach - origin) / cell);
    if (!(hi - lo < 1e7)) throw InputError("sigma", "covers more than 10^7 cells, got " + valueText(sigma));
    if (!(std::abs(lo) < 1e9 && std::abs(hi) < 1e9)) throw InputError("centre", "lies more than 10^9 cells from the grid");
    first = static_cast<int>(lo);
    weights.resize(static_cast<std::size_t>(hi - lo) + 1);
    // Distances are taken relative to the nearest sample so that the largest weight is 1 and
    // the sum never underflows, however small sigma is.
    double nearest = std::numeric_limits<double>::infinity();
    for (std::size_t t = 0; t < weights.size(); ++t)
      nearest = std::min(nearest, std::abs(origin + (first + static_cast<double>(t)) * cell - centre));
    double total = 0.0;
    for (std::size_t t = 0; t < weights.size(); ++t) {
      const double d = origin + (first + static_cast<double>(t)) * cell - centre;
      weights[t] = std::exp(-(d * d - nearest * nearest) / (2.0 * sigma * sigma));
      total += weights[t];
    }
    for (double& w : weights) w /= total;
  }
};

}  // namespace

Grid<Vec2> materialWarp(const Grid<float>& heights, const Grid<Vec2>* currents, const MaterialProperties& material) {
  checkFinite(material.mass, "mass");
  checkFinite(material.fluidFactor, "fluidFactor");
  const GridGeometry& g = heights.geometry();
  checkGeometry(g, heights.size(), "heights");
  for (float h : heights.values())
    if (!std::isfinite(h)) throw InputError("heights", "contains a non-finite height");
  if (currents) {
    checkSameSize(g, *currents, "currents");
    for (const Vec2& w : currents->values())
      if (!isFinite(w)) throw InputError("currents", "contains a non-finite velocity");
  }
  Grid<Vec2> warp(g);
  const int nx = g.nx, ny = g.ny;
  auto slope = [&](int a, int b, int n, auto at, double cell) {
    if (n < 2) return 0.0;
    const int lo = std::max(a - 1, 0), hi = std::min(a + 1, n - 1);
    return (static_cast<double>(at(hi, b)) - static_cast<double>(at(lo, b))) / ((hi - lo) * cell);
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, ny, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int j = rows.begin(); j != rows.end(); ++j)
      for (int i = 0; i < nx; ++i) {
        const double gx = slope(
            i, j, nx, [&](int a, int b) { return heights(a, b); }, g.cellSize.x);
        const double gy = slope(
            j, i, ny, [&](int a, int b) { return heights(b, a); }, g.cellSize.y);
        Vec2 phi{-material.mass * gx, -material.mass * gy};
        if (currents) phi += material.fluidFactor * (*currents)(i, j);
        warp(i, j) = phi;
      }
  });
  return warp;
}

double stableTimeStep(const GridGeometry& geometry, const Grid<Vec2>& warp, const MaterialProperties& material) {
  checkMaterial(material);
  checkGeometry(geometry, geometry.count(), "geometry");
  checkSameSize(geometry, warp, "warp");
  checkWarp(warp);
  return 1.0 / inverseStableStep(geometry, maxCourantRate(geometry, warp), material);
}

TransportReport transportToSteadyState(Grid<double>& field, const Grid<double>& source, const Grid<Vec2>& warp,
                                       const MaterialProperties& material, const TransportSettings& settings) {
  const double limit = checkRun(field, source, warp, material);
  checkFinite(settings.tolerance, "tolerance");
  if (!(settings.tolerance > 0.0)) throw InputError("tolerance", "must be > 0, got " + valueText(settings.tolerance));
  if (settings.maxSteps < 1) throw InputError("maxSteps", "must be >= 1, got " + std::to_string(settings.maxSteps));
  const double dt = chooseStep(settings.timeStep, limit);
  TransportReport report;
  if (field.size() == 0) {
    report.steady = true;
    return report;
  }
  EulerScheme scheme(field, source, warp, material, dt);
  // Over-relaxation: the optimal factor of a symmetric problem whose Jacobi iteration contracts by
  // rho; when the warp makes the residual grow instead, it falls back towards Gauss-Seidel (1).
  const double rho = scheme.jacobiBound();
  double omega = std::min(kMaxOverRelaxation, 2.0 / (1.0 + std::sqrt(std::max(0.0, 1.0 - rho * rho))));
  report.rate = scheme.rate(report.peak);
  report.steady = isSteady(report.rate, report.peak, material.decay, settings.tolerance);
  int growing = 0;
  while (report.steps < settings.maxSteps && !report.steady) {
    scheme.relax(omega);
    ++report.steps;
    const double previous = report.rate;
    report.rate = scheme.rate(report.peak);
    report.steady = isSteady(report.rate, report.peak, material.decay, settings.tolerance);
    growing = report.rate > previous ? growing + 1 : 0;
    if (growing >= 2 && omega > 1.0) {
      omega = 1.0 + 0.5 * (omega - 1.0);
      growing = 0;
    }
  }
  scheme.copyTo(field);
  return report;
}

TransportReport transportFor(Grid<double>& field, const Grid<double>& source, const Grid<Vec2>& warp,
                             const MaterialProperties& material, double duration, double timeStep) {
  const double limit = checkRun(field, source, warp, material);
  checkFinite(duration, "duration");
  if (duration < 0.0) throw InputError("duration", "must be >= 0, got " + valueText(duration));
  const double longest = chooseStep(timeStep, limit);
  TransportReport report;
  if (duration == 0.0 || field.size() == 0) return report;
  const double count = std::max(1.0, std::ceil(duration / longest - kStepSlack));
  if (!(count <= 1e9)) throw InputError("duration", "needs more than 10^9 steps, got " + valueText(duration) + " s");
  const int steps = static_cast<int>(count);
  const double dt = duration / steps;
  EulerScheme scheme(field, source, warp, material, dt);
  for (; report.steps < steps; ++report.steps) report.rate = scheme.step(report.peak);
  report.time = duration;
  report.steady = isSteady(report.rate, report.peak, material.decay, TransportSettings{}.tolerance);
  scheme.copyTo(field);
  return report;
}

void addGaussian(Grid<double>& rate, Vec2 centre, double sigma, double amount) {
  const GridGeometry& g = rate.geometry();
  checkGeometry(g, rate.size(), "rate");
  if (!isFinite(centre)) throw InputError("centre", "must be finite");
  checkFinite(sigma, "sigma");
  if (!(sigma > 0.0)) throw InputError("sigma", "must be > 0, got " + valueText(sigma));
  checkFinite(amount, "amount");
  const LatticeGaussian wx(centre.x, g.origin.x, g.cellSize.x, sigma);
  const LatticeGaussian wy(centre.y, g.origin.y, g.cellSize.y, sigma);
  const double density = amount / (g.cellSize.x * g.cellSize.y);
  const int i0 = std::max(wx.first, 0), i1 = std::min(wx.first + static_cast<int>(wx.weights.size()), g.nx);
  const int j0 = std::max(wy.first, 0), j1 = std::min(wy.first + static_cast<int>(wy.weights.size()), g.ny);
  for (int j = j0; j < j1; ++j) {
    const double row = density * wy.weights[static_cast<std::size_t>(j - wy.first)];
    for (int i = i0; i < i1; ++i) rate(i, j) += row * wx.weights[static_cast<std::size_t>(i - wx.first)];
  }
}

}  // namespace Atoll::ecosystem
