// Environmental materials (thesis §3.5.1): the advection-diffusion-reaction transport against
// closed-form truths (exponential decay, the 2D point-source Green's function K0, mass balance,
// rigid advection of a Gaussian, the warp of a plane), steady-state detection, determinism and
// input errors.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <numbers>
#include <string>

#include "atoll/core/Error.h"
#include "atoll/ecosystem/MaterialTransport.h"

namespace {

using Atoll::Grid;
using Atoll::GridGeometry;
using Atoll::InputError;
using Atoll::Vec2;
using namespace Atoll::ecosystem;

GridGeometry geometry(int nx, int ny, Vec2 origin = {0, 0}, Vec2 cell = {1, 1}) { return {nx, ny, origin, cell}; }

double total(const Grid<double>& g) {
  double s = 0.0;
  for (double v : g.values()) s += v;
  return s * g.geometry().cellSize.x * g.geometry().cellSize.y;
}

// Field of the InputError that f throws, or "" when it throws none.
std::string errorField(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.field();
  }
  return "";
}

TEST(EcosystemTransport, DecayAloneIsGeometric) {
  const GridGeometry g = geometry(7, 5);
  Grid<double> field(g, 0.0);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) field(i, j) = 1.0 + 0.5 * i + 0.25 * j;
  const Grid<double> initial = field;
  const MaterialProperties material{0.0, 0.0, 0.0, 0.5};
  const double dt = 0.001;
  const int n = 2000;
  const TransportReport report = transportFor(field, Grid<double>(g, 0.0), Grid<Vec2>(g), material, n * dt, dt);
  ASSERT_EQ(report.steps, n);
  const double usedStep = report.time / report.steps;
  const double euler = std::pow(1.0 - material.decay * usedStep, n);
  const double exact = std::exp(-material.decay * report.time);
  double worstEuler = 0.0, worstExact = 0.0;
  for (std::size_t q = 0; q < field.size(); ++q) {
    worstEuler = std::max(worstEuler, std::abs(field.values()[q] / (initial.values()[q] * euler) - 1.0));
    worstExact = std::max(worstExact, std::abs(field.values()[q] / (initial.values()[q] * exact) - 1.0));
  }
  std::printf("decay: max relative error vs (1 - k dt)^n %.3g, vs exp(-k t) %.3g\n", worstEuler, worstExact);
  EXPECT_LT(worstEuler, 1e-12);
  EXPECT_LT(worstExact, 1e-3);
}

// A point source Q [amount/s] with diffusion D and decay k in the plane settles on
// M(r) = Q / (2 pi D) K0(r sqrt(k / D)).
struct PointSource {
  double D = 1.0, k = 0.04, Q = 1.0;
  int half = 80;
  GridGeometry g = geometry(2 * half + 1, 2 * half + 1, {-80.0, -80.0});
  Grid<double> field{g, 0.0};
  Grid<double> source{g, 0.0};
  TransportReport report;

  PointSource() {
    source(half, half) = Q;  // a cell of 1 m^2
    TransportSettings settings;
    settings.tolerance = 1e-6;
    report = transportToSteadyState(field, source, Grid<Vec2>(g), {0.0, 0.0, D, k}, settings);
  }
};

TEST(EcosystemTransport, PointSourceSettlesOnBesselK0) {
  const PointSource run;
  EXPECT_TRUE(run.report.steady);
  EXPECT_LT(run.report.steps, TransportSettings{}.maxSteps);
  const double decayLength = std::sqrt(run.D / run.k);  // 5 cells
  double worst = 0.0;
  int compared = 0;
  for (int dj = -15; dj <= 15; ++dj)
    for (int di = -15; di <= 15; ++di) {
      const double r = std::hypot(di, dj);
      if (r < 3.0 || r > 3.0 * decayLength) continue;
      const double truth = run.Q / (2.0 * std::numbers::pi * run.D) * std::cyl_bessel_k(0.0, r / decayLength);
      worst = std::max(worst, std::abs(run.field(run.half + di, run.half + dj) / truth - 1.0));
      ++compared;
    }
  std::printf("point source: %d steps, max relative error vs Q/(2 pi D) K0(r/L) over %d cells, 3 <= r <= %g: %.3g\n",
              run.report.steps, compared, 3.0 * decayLength, worst);
  EXPECT_LT(worst, 0.03);
}

TEST(EcosystemTransport, SteadyStateDecayRemovesWhatIsDeposited) {
  const PointSource run;
  const double balance = total(run.field) * run.k / run.Q;
  std::printf("point source: k * integral(M) / Q = %.6f\n", balance);
  EXPECT_NEAR(balance, 1.0, 2e-4);

  // Gaussian sources carried by a uniform current, on cells of 2 x 1 m, 20 downstream decay
  // lengths (about 11 m) from the border.
  const GridGeometry g = geometry(240, 320, {-120.0, -80.0}, {2.0, 1.0});
  Grid<double> source(g, 0.0);
  addGaussian(source, {100.0, 60.0}, 6.0, 3.0);
  addGaussian(source, {140.0, 90.0}, 3.0, 1.5);
  const Grid<Vec2> warp(g, Vec2{0.3, -0.2});
  Grid<double> field(g, 0.0);
  TransportSettings settings;
  settings.tolerance = 1e-6;
  const MaterialProperties material{0.0, 1.0, 2.0, 0.05};
  const TransportReport report = transportToSteadyState(field, source, warp, material, settings);
  ASSERT_TRUE(report.steady);
  const double drifted = total(field) * material.decay / total(source);
  std::printf("drifting gaussians: %d steps, k * integral(M) / integral(S) = %.6f\n", report.steps, drifted);
  EXPECT_NEAR(drifted, 1.0, 1e-4);
}

TEST(EcosystemTransport, UniformWarpCarriesAGaussian) {
  const GridGeometry g = geometry(100, 80);
  Grid<double> field(g, 0.0);
  const Vec2 start{25.3, 24.6};
  addGaussian(field, start, 3.0, 10.0);
  const double before = total(field);
  const Vec2 phi{1.0, 0.5};
  const MaterialProperties material{0.0, 0.0, 0.0, 1e-6};
  const double duration = 30.0;
  const TransportReport report = transportFor(field, Grid<double>(g, 0.0), Grid<Vec2>(g, phi), material, duration);
  EXPECT_EQ(report.time, duration);
  Vec2 centroid;
  double mass = 0.0, lowest = 0.0;
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      centroid += field(i, j) * g.position(i, j);
      mass += field(i, j);
      lowest = std::min(lowest, field(i, j));
    }
  centroid = centroid * (1.0 / mass);
  const Vec2 expected = start + duration * phi;
  const double after = total(field);
  std::printf("advection: %d steps, centroid off by (%.3g, %.3g) m, mass change %.3g\n", report.steps, centroid.x - expected.x,
              centroid.y - expected.y, after / before - 1.0);
  EXPECT_NEAR(centroid.x, expected.x, 1.0);
  EXPECT_NEAR(centroid.y, expected.y, 1.0);
  EXPECT_NEAR(after / before, 1.0, 1e-3);
  EXPECT_GE(lowest, 0.0);
}

TEST(EcosystemTransport, WarpOfAPlaneIsMinusMassTimesSlopePlusCurrent) {
  const GridGeometry g = geometry(9, 6, {-4.0, 2.0}, {2.0, 1.0});
  const double a = 0.25, b = -0.5;
  Grid<float> heights(g);
  Grid<Vec2> currents(g);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      const Vec2 p = g.position(i, j);
      heights(i, j) = static_cast<float>(a * p.x + b * p.y);
      currents(i, j) = {0.1 * i, -0.2 * j + 0.05 * i};
    }
  const MaterialProperties material{1.5, 0.7, 1.0, 0.1};
  const Grid<Vec2> warp = materialWarp(heights, &currents, material);
  const Grid<Vec2> still = materialWarp(heights, nullptr, material);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      EXPECT_DOUBLE_EQ(warp(i, j).x, -material.mass * a + material.fluidFactor * currents(i, j).x);
      EXPECT_DOUBLE_EQ(warp(i, j).y, -material.mass * b + material.fluidFactor * currents(i, j).y);
      EXPECT_DOUBLE_EQ(still(i, j).x, -material.mass * a);
      EXPECT_DOUBLE_EQ(still(i, j).y, -material.mass * b);
    }
}

TEST(EcosystemTransport, SteadyStateIsDetected) {
  const GridGeometry g = geometry(48, 40, {0, 0}, {10.0, 10.0});
  Grid<double> source(g, 0.0);
  addGaussian(source, {200.0, 180.0}, 25.0, 100.0);
  addGaussian(source, {330.0, 250.0}, 15.0, -20.0);  // an absorber
  const Grid<Vec2> warp(g, Vec2{0.5, 0.2});
  const MaterialProperties material{0.0, 1.0, 50.0, 0.1};
  TransportSettings settings;
  settings.tolerance = 1e-6;
  Grid<double> field(g, 0.0);
  const TransportReport first = transportToSteadyState(field, source, warp, material, settings);
  ASSERT_TRUE(first.steady);
  EXPECT_GT(first.steps, 10);
  EXPECT_LE(first.rate, settings.tolerance * material.decay * first.peak);
  for (double v : field.values()) EXPECT_GE(v, 0.0);

  const TransportReport again = transportToSteadyState(field, source, warp, material, settings);
  EXPECT_TRUE(again.steady);
  EXPECT_EQ(again.steps, 0);  // already steady: no sweep

  Grid<double> cold(g, 0.0);
  settings.maxSteps = 5;
  const TransportReport cut = transportToSteadyState(cold, source, warp, material, settings);
  EXPECT_FALSE(cut.steady);
  EXPECT_EQ(cut.steps, 5);
  EXPECT_GT(cut.rate, 0.0);
}

TEST(EcosystemTransport, AbsorptionTakesOnlyWhatIsThere) {
  const GridGeometry g = geometry(10, 10);
  Grid<double> field(g, 0.0);
  field(2, 2) = 1.0;
  const Grid<double> source(g, -5.0);
  const TransportReport report = transportToSteadyState(field, source, Grid<Vec2>(g, Vec2{0.3, 0.0}), {0.0, 1.0, 0.5, 0.2});
  EXPECT_TRUE(report.steady);
  for (double v : field.values()) EXPECT_EQ(v, 0.0);
}

TEST(EcosystemTransport, SameFieldForAnyThreadCount) {
  const GridGeometry g = geometry(96, 64, {0, 0}, {10.0, 10.0});
  Grid<float> heights(g);
  Grid<Vec2> currents(g);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      heights(i, j) = static_cast<float>(20.0 * std::sin(0.1 * i) * std::cos(0.13 * j));
      currents(i, j) = {std::cos(0.05 * j), std::sin(0.07 * i)};
    }
  const MaterialProperties material{0.3, 0.8, 40.0, 0.1};
  const Grid<Vec2> warp = materialWarp(heights, &currents, material);
  Grid<double> source(g, 0.0);
  addGaussian(source, {300.0, 300.0}, 30.0, 50.0);
  addGaussian(source, {700.0, 200.0}, 20.0, 30.0);
  auto run = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    Grid<double> field(g, 0.0);
    const TransportReport report = transportToSteadyState(field, source, warp, material);
    EXPECT_TRUE(report.steady);
    return field;
  };
  const Grid<double> one = run(1), two = run(2);
  ASSERT_EQ(one.size(), two.size());
  EXPECT_EQ(std::memcmp(one.data(), two.data(), one.size() * sizeof(double)), 0);
}

TEST(EcosystemTransport, StableStepFollowsTheLimit) {
  const GridGeometry g = geometry(4, 3, {0, 0}, {2.0, 4.0});
  Grid<Vec2> warp(g, Vec2{0.0, 0.0});
  warp(1, 1) = {-3.0, 2.0};
  warp(2, 2) = {1.0, 6.0};
  const MaterialProperties material{0.0, 0.0, 2.0, 0.25};
  // 2 D (1/4 + 1/16) + max(3/2 + 2/4, 1/2 + 6/4) + k
  EXPECT_DOUBLE_EQ(stableTimeStep(g, warp, material), 1.0 / (4.0 * 0.3125 + 2.0 + 0.25));
}

TEST(EcosystemTransport, GaussianDepositsItsAmount) {
  const GridGeometry g = geometry(60, 80, {-3.0, 5.0}, {1.0, 0.5});
  for (double sigma : {0.01, 0.3, 2.5, 4.0}) {
    Grid<double> rate(g, 0.0);
    addGaussian(rate, {25.37, 24.81}, sigma, 3.5);
    EXPECT_NEAR(total(rate), 3.5, 1e-12) << "sigma " << sigma;
  }
  Grid<double> rate(g, 0.0);
  addGaussian(rate, {20.0, 25.0}, 4.0, -2.0);
  EXPECT_NEAR(total(rate), -2.0, 1e-12);
  // Its peak is the continuous Gaussian's amount / (2 pi sigma^2), up to the cut at 4 sigma.
  const double peak = -2.0 / (2.0 * std::numbers::pi * 16.0);
  EXPECT_NEAR(rate(23, 40) / peak, 1.0, 2e-4);
  Grid<double> clipped(g, 0.0);
  addGaussian(clipped, {-3.0, 30.0}, 3.0, 1.0);  // on the border: half of it falls outside
  EXPECT_NEAR(total(clipped), 0.5, 0.1);
}

TEST(EcosystemTransport, ErrorsNameTheField) {
  const GridGeometry g = geometry(8, 6);
  const Grid<Vec2> warp(g);
  const Grid<double> source(g, 0.0);
  const MaterialProperties ok{0.0, 0.0, 1.0, 0.1};
  auto steady = [&](Grid<double> field, const Grid<double>& s, const Grid<Vec2>& w, MaterialProperties m,
                    TransportSettings settings = {}) { transportToSteadyState(field, s, w, m, settings); };
  const Grid<double> field(g, 0.0);
  EXPECT_EQ(errorField([&] { steady(field, source, warp, {0.0, 0.0, 1.0, 0.0}); }), "decay");
  EXPECT_EQ(errorField([&] { steady(field, source, warp, {0.0, 0.0, 1.0, NAN}); }), "decay");
  EXPECT_EQ(errorField([&] { steady(field, source, warp, {0.0, 0.0, -1.0, 0.1}); }), "diffusion");
  EXPECT_EQ(errorField([&] { steady(field, source, warp, {NAN, 0.0, 1.0, 0.1}); }), "mass");
  EXPECT_EQ(errorField([&] { steady(field, source, warp, {0.0, INFINITY, 1.0, 0.1}); }), "fluidFactor");
  EXPECT_EQ(errorField([&] { steady(field, Grid<double>(geometry(8, 5)), warp, ok); }), "source");
  EXPECT_EQ(errorField([&] { steady(field, source, Grid<Vec2>(geometry(7, 6)), ok); }), "warp");
  Grid<double> badSource(g, 0.0);
  badSource(3, 2) = NAN;
  EXPECT_EQ(errorField([&] { steady(field, badSource, warp, ok); }), "source");
  Grid<Vec2> badWarp(g);
  badWarp(1, 1) = {INFINITY, 0.0};
  EXPECT_EQ(errorField([&] { steady(field, source, badWarp, ok); }), "warp");
  Grid<double> negative(g, 0.0);
  negative(0, 0) = -1.0;
  EXPECT_EQ(errorField([&] { steady(negative, source, warp, ok); }), "field");
  EXPECT_EQ(errorField([&] { steady(Grid<double>(geometry(8, 6, {0, 0}, {0.0, 1.0})), source, warp, ok); }), "field.cellSize");
  EXPECT_EQ(errorField([&] { steady(field, source, warp, ok, {0.0, 10, 0.0}); }), "tolerance");
  EXPECT_EQ(errorField([&] { steady(field, source, warp, ok, {1e-4, 0, 0.0}); }), "maxSteps");
  EXPECT_EQ(errorField([&] { steady(field, source, warp, ok, {1e-4, 10, 1.0}); }), "timeStep");
  EXPECT_EQ(errorField([&] { steady(field, source, warp, ok, {1e-4, 10, -0.1}); }), "timeStep");
  EXPECT_EQ(errorField([&] { steady(field, source, warp, ok, {1e-4, 10, 0.2}); }), "");
  EXPECT_EQ(errorField([&] {
              Grid<double> f(g, 0.0);
              transportFor(f, source, warp, ok, -1.0);
            }),
            "duration");
  const Grid<Vec2> smallCurrents(geometry(2, 2));
  EXPECT_EQ(errorField([&] { materialWarp(Grid<float>(g), &smallCurrents, ok); }), "currents");
  Grid<float> badHeights(g);
  badHeights(2, 3) = NAN;
  EXPECT_EQ(errorField([&] { materialWarp(badHeights, nullptr, ok); }), "heights");
  EXPECT_EQ(errorField([&] { stableTimeStep(g, Grid<Vec2>(geometry(3, 3)), ok); }), "warp");
  Grid<double> rate(g, 0.0);
  EXPECT_EQ(errorField([&] { addGaussian(rate, {1.0, 1.0}, 0.0, 1.0); }), "sigma");
  EXPECT_EQ(errorField([&] { addGaussian(rate, {1.0, 1.0}, 1.0, NAN); }), "amount");
  EXPECT_EQ(errorField([&] { addGaussian(rate, {NAN, 1.0}, 1.0, 1.0); }), "centre");
}

}  // namespace
