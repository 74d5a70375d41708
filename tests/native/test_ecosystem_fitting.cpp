/// @file test_ecosystem_fitting.cpp
/// @brief Skeleton fitting (thesis §3.4.2) against closed forms: the maximum of analytic fields,
/// the water-level isoline of a cone, length and area targets, the orientation along a slope,
/// simple outlines, determinism and input errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <numbers>
#include <string>

#include "atoll/core/Error.h"
#include "atoll/ecosystem/SkeletonFitting.h"

using Atoll::Grid;
using Atoll::GridGeometry;
using Atoll::InputError;
using Atoll::Vec2;
using namespace Atoll::ecosystem;

namespace {

constexpr double kPi = std::numbers::pi;

// A field of nx × ny samples, 1 m apart from the origin, Γ(p) at every sample.
FieldSampler sampled(int nx, int ny, const std::function<double(Vec2)>& gamma) {
  GridGeometry g;
  g.nx = nx;
  g.ny = ny;
  g.cellSize = {1.0, 1.0};
  Grid<double> field(g);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) field(i, j) = gamma(g.position(i, j));
  }
  return FieldSampler(std::move(field));
}

// The cone of the reference case: H(p) = h0 − s |p − c|, water level L, so the coast is the
// circle of radius r0 = (h0 − L) / s around c.
constexpr double kH0 = 30.0, kSlope = 0.5, kLevel = 20.0, kR0 = (kH0 - kLevel) / kSlope;
const Vec2 kCentre{50.3, 49.6};
double coneHeight(Vec2 p) { return kH0 - kSlope * Atoll::length(p - kCentre); }
FieldSampler coastField() {
  return sampled(101, 101, [](Vec2 p) { return -std::abs(coneHeight(p) - kLevel); });
}

double meanRadialError(const Skeleton& s) {
  double sum = 0.0;
  for (const Vec2& p : s.points) sum += std::abs(Atoll::length(p - kCentre) - kR0);
  return sum / s.points.size();
}

double largestRadialError(const Skeleton& s) {
  double worst = 0.0;
  for (const Vec2& p : s.points) worst = std::max(worst, std::abs(Atoll::length(p - kCentre) - kR0));
  return worst;
}

template <class F>
std::string fieldOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.field();
  }
  return "<no error>";
}

}  // namespace

TEST(FieldSampler, ReadsALinearFieldExactlyAndClampsAtTheBorder) {
  const FieldSampler gamma = sampled(11, 7, [](Vec2 p) { return 2.0 * p.x - 3.0 * p.y + 1.0; });
  for (Vec2 p : {Vec2{0.0, 0.0}, Vec2{3.3, 2.7}, Vec2{9.99, 5.01}, Vec2{10.0, 6.0}}) {
    EXPECT_NEAR(gamma.value(p), 2.0 * p.x - 3.0 * p.y + 1.0, 1e-12);
    EXPECT_NEAR(gamma.gradient(p).x, 2.0, 1e-12);
    EXPECT_NEAR(gamma.gradient(p).y, -3.0, 1e-12);
  }
  EXPECT_NEAR(gamma.value({-5.0, 20.0}), gamma.value({0.0, 6.0}), 1e-12);
  EXPECT_EQ(gamma.clamp({-5.0, 20.0}), (Vec2{0.0, 6.0}));
  EXPECT_EQ(gamma.upper(), (Vec2{10.0, 6.0}));
}

TEST(PointFitting, ClimbsToTheMaximumOfAQuadraticField) {
  const Vec2 c{23.37, 41.81};
  const FieldSampler gamma = sampled(64, 64, [&](Vec2 p) { return -Atoll::length2(p - c); });
  Vec2 p{5.0, 5.0};
  const FitReport r = fitPoint(p, gamma, {.iterations = 500});
  EXPECT_TRUE(r.converged);
  std::printf("quadratic maximum: error %.2e cells after %d iterations\n", Atoll::length(p - c), r.iterations);
  EXPECT_LT(Atoll::length(p - c), 0.01);
  EXPECT_NEAR(r.energy, -gamma.value(p), 1e-12);
}

TEST(PointFitting, ClimbsToTheTopOfAGaussianBump) {
  const Vec2 c{30.4, 27.7};
  const double sigma = 6.0;
  const FieldSampler gamma = sampled(64, 64, [&](Vec2 p) { return std::exp(-Atoll::length2(p - c) / (2 * sigma * sigma)); });
  Vec2 p{18.0, 36.0};
  const FitReport r = fitPoint(p, gamma, {.iterations = 500});
  EXPECT_TRUE(r.converged);
  std::printf("gaussian maximum: error %.3f cells\n", Atoll::length(p - c));
  EXPECT_LT(Atoll::length(p - c), 0.1);
}

TEST(PointFitting, StopsAtTheBorderWhenTheFieldRisesBeyondIt) {
  const FieldSampler gamma = sampled(20, 20, [](Vec2 p) { return p.x; });
  Vec2 p{3.0, 7.0};
  const FitReport r = fitPoint(p, gamma);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(p.x, 19.0, 1e-9);
  EXPECT_NEAR(p.y, 7.0, 1e-9);
}

TEST(RegionFitting, SettlesOnTheWaterLevelIsolineOfACone) {
  const FieldSampler gamma = coastField();
  Skeleton region = initialRegion(kCentre + Vec2{4.0, -3.0}, kPi * 14.0 * 14.0, 32);
  FitSettings s;
  s.iterations = 2000;
  s.lambdaInside = 0.0;
  s.lambdaBorder = 1.0;
  const double target = kPi * kR0 * kR0;
  const FitReport r = fitRegion(region, gamma, target, s);
  const double radial = meanRadialError(region), areaError = std::abs(area(region) - target) / target;
  std::printf("cone region: mean radial error %.3f cells (largest %.3f), area error %.2f %%, %d iterations, converged %d\n",
              radial, largestRadialError(region), 100 * areaError, r.iterations, r.converged);
  EXPECT_EQ(region.points.size(), 32u);
  EXPECT_LT(radial, 1.0);
  EXPECT_LT(areaError, 0.05);
  EXPECT_FALSE(selfIntersects(region));
}

TEST(CurveFitting, SettlesOnTheWaterLevelIsolineOfACone) {
  const FieldSampler gamma = coastField();
  const double target = 0.25 * 2.0 * kPi * kR0;
  // A straight coast tangent to the circle of radius 0.85 r0: its ends lie outside the isoline.
  Skeleton curve = initialCurve(kCentre + Vec2{0.0, 0.85 * kR0}, {1.0, 0.0}, target, 32);
  FitSettings s;
  s.iterations = 2000;
  const FitReport r = fitCurve(curve, gamma, target, s);
  const double lengthError = std::abs(length(curve) - target) / target;
  std::printf("cone curve: largest radial error %.3f cells (mean %.3f), length error %.2f %%, %d iterations, converged %d\n",
              largestRadialError(curve), meanRadialError(curve), 100 * lengthError, r.iterations, r.converged);
  EXPECT_EQ(curve.points.size(), 32u);
  EXPECT_LT(largestRadialError(curve), 1.0);
  EXPECT_LT(lengthError, 0.05);
}

TEST(CurveFitting, ReachesItsTargetLengthOnAFlatField) {
  const FieldSampler gamma = sampled(80, 80, [](Vec2) { return 0.0; });
  for (double start : {20.0, 45.0}) {
    Skeleton curve = initialCurve({40.0, 40.0}, {1.0, 1.0}, start, 16);
    FitSettings s;
    s.iterations = 2000;
    fitCurve(curve, gamma, 30.0, s);
    std::printf("flat curve from %.0f m: length error %.3f %%\n", start, 100 * std::abs(length(curve) - 30.0) / 30.0);
    EXPECT_NEAR(length(curve), 30.0, 0.02 * 30.0);
  }
}

TEST(RegionFitting, ReachesItsTargetAreaOnAFlatField) {
  const FieldSampler gamma = sampled(80, 80, [](Vec2) { return 0.0; });
  for (double start : {200.0, 500.0}) {
    Skeleton region = initialRegion({40.0, 40.0}, start, 24);
    FitSettings s;
    s.iterations = 2000;
    fitRegion(region, gamma, 300.0, s);
    std::printf("flat region from %.0f m2: area error %.3f %%\n", start, 100 * std::abs(area(region) - 300.0) / 300.0);
    EXPECT_NEAR(area(region), 300.0, 0.02 * 300.0);
  }
}

TEST(RegionFitting, EnclosesTheHighGroundWithTheInsideIntegral) {
  // Γ = +1 on a disk of radius 12, −1 outside (smoothed over 2 m): a region defined by what it
  // contains (λ2 = 0) with the disk's area as target covers the disk.
  const Vec2 c{40.2, 39.7};
  const FieldSampler gamma = sampled(81, 81, [&](Vec2 p) { return std::tanh((12.0 - Atoll::length(p - c)) / 2.0); });
  Skeleton region = initialRegion(c + Vec2{5.0, 3.0}, kPi * 8.0 * 8.0, 32);
  FitSettings s;
  s.iterations = 2000;
  s.lambdaInside = 1.0;
  s.lambdaBorder = 0.0;
  fitRegion(region, gamma, kPi * 144.0, s);
  const Vec2 m = centre(region);
  std::printf("inside disk: centre off by %.3f cells, area error %.2f %%\n", Atoll::length(m - c),
              100 * std::abs(area(region) - kPi * 144.0) / (kPi * 144.0));
  EXPECT_LT(Atoll::length(m - c), 1.0);
  EXPECT_NEAR(area(region), kPi * 144.0, 0.05 * kPi * 144.0);
}

TEST(CurveFitting, TheGradientEnergyOrientsTheCurveDownhill) {
  // Γ = −H with H = a x: downhill is −x. The curve starts along the contour (the y axis).
  const double a = 0.2;
  const FieldSampler gamma = sampled(101, 101, [&](Vec2 p) { return -a * p.x; });
  const Skeleton start = initialCurve({50.0, 50.0}, {0.0, 1.0}, 30.0, 24);
  const auto orientation = [](const Skeleton& s) {
    const Vec2 d = s.points.back() - s.points.front();
    return dot(d, Vec2{-1.0, 0.0}) / Atoll::length(d);  // cos of the angle to downhill
  };
  FitSettings s;
  s.iterations = 3000;
  s.alphaExternal = 0.0;
  s.alphaGradient = 1.0;
  Skeleton oriented = start;
  fitCurve(oriented, gamma, 30.0, s);
  s.alphaGradient = 0.0;
  Skeleton free = start;
  fitCurve(free, gamma, 30.0, s);
  std::printf("slope: cos to downhill %.4f with alpha_g = 1, %.4f with alpha_g = 0; length %.2f m\n", orientation(oriented),
              orientation(free), length(oriented));
  EXPECT_GT(orientation(oriented), 0.9);  // and from its first point to its last it runs downhill
  EXPECT_LT(std::abs(orientation(free)), 0.1);
  EXPECT_NEAR(length(oriented), 30.0, 0.05 * 30.0);
}

TEST(RegionFitting, NeverCrossesItselfOnAFigureEightField) {
  // Γ = +1 on two disks of radius 8, 24 m apart, −1 elsewhere (smoothed over 1 m), defined by its
  // inside, with the two disks' area as target: the outline pinches into a figure eight, and past
  // the pinch the crossed outline would have a lower energy (its inverted loop counts negatively).
  const Vec2 c{40.0, 40.0};
  const FieldSampler gamma = sampled(81, 81, [&](Vec2 p) {
    const double d = std::min(Atoll::length(p - c - Vec2{12.0, 0.0}), Atoll::length(p - c + Vec2{12.0, 0.0}));
    return std::tanh(8.0 - d);
  });
  Skeleton region = initialRegion(c, kPi * 16.0 * 16.0, 64);
  FitSettings s;
  s.iterations = 3000;
  s.samples = 64;
  s.alphaShape = 1.0;
  s.alphaInternal = 1e-5;  // a neck that is free to pinch
  s.lambdaInside = 1.0;
  s.lambdaBorder = 0.0;
  int steps = 0, crossings = 0;
  s.onStep = [&](const Skeleton& k) {
    ++steps;
    if (selfIntersects(k)) ++crossings;
  };
  const double target = 2.0 * kPi * 64.0, before = regionEnergy(region, gamma, target, s);
  const FitReport r = fitRegion(region, gamma, target, s);
  double waist = INFINITY;  // half-width of the outline between the disks
  for (const Vec2& p : region.points) {
    if (std::abs(p.x - c.x) < 4.0) waist = std::min(waist, std::abs(p.y - c.y));
  }
  std::printf("figure eight: converged %d, %d steps, %d refused crossings, waist half-width %.2f m, energy %.4f -> %.4f\n",
              r.converged, steps, r.rejectedCrossings, waist, before, r.energy);
  EXPECT_GT(steps, 10);
  EXPECT_GT(r.rejectedCrossings, 0);  // the guard was needed
  EXPECT_LT(waist, 1.0);              // the outline did pinch
  EXPECT_EQ(crossings, 0);
  EXPECT_FALSE(selfIntersects(region));
  EXPECT_LT(r.energy, before);
}

TEST(SkeletonEnergy, MatchesClosedForms) {
  // A straight, evenly spaced curve at its target length on Γ = 0: only the tension, α_i.
  const FieldSampler flat = sampled(50, 50, [](Vec2) { return 0.0; });
  FitSettings s;
  s.alphaInternal = 0.5;
  EXPECT_NEAR(curveEnergy(initialCurve({25.0, 25.0}, {1.0, 2.0}, 20.0, 11), flat, 20.0, s), 0.5, 1e-12);
  // E_shape alone: ((L − T) / T)².
  s.alphaInternal = 0.0;
  s.alphaShape = 3.0;
  EXPECT_NEAR(curveEnergy(initialCurve({25.0, 25.0}, {1.0, 0.0}, 20.0, 5), flat, 16.0, s), 3.0 * 0.0625, 1e-12);

  // The inside integral on Γ = x over the square [10, 30] x [5, 25]: −λ1 ∫ x dA / A = −λ1 x̄ A_sq / A.
  const FieldSampler ramp = sampled(50, 50, [](Vec2 p) { return p.x; });
  Skeleton square{SkeletonKind::Region, {{10.0, 5.0}, {30.0, 5.0}, {30.0, 25.0}, {10.0, 25.0}}};
  FitSettings r;
  r.alphaInternal = 0.0;
  r.alphaShape = 0.0;
  r.lambdaBorder = 0.0;
  r.lambdaInside = 2.0;
  EXPECT_NEAR(regionEnergy(square, ramp, 800.0, r), -2.0 * 20.0 * 400.0 / 800.0, 1e-9);
  // Either orientation.
  std::reverse(square.points.begin(), square.points.end());
  EXPECT_NEAR(regionEnergy(square, ramp, 800.0, r), -2.0 * 20.0 * 400.0 / 800.0, 1e-9);
  // The border integral on the same square: −λ2 ∮ x ds / ℓ, ∮ x ds = 20 (10 + 30) + 2 · 20 · 20.
  r.lambdaInside = 0.0;
  r.lambdaBorder = 1.0;
  const double ell = 2.0 * std::sqrt(kPi * 800.0);
  EXPECT_NEAR(regionEnergy(square, ramp, 800.0, r), -(20.0 * 40.0 + 800.0) / ell, 1e-9);
}

TEST(SkeletonFitting, IsDeterministic) {
  const FieldSampler gamma = coastField();
  FitSettings s;
  s.iterations = 300;
  s.lambdaInside = 0.0;
  Skeleton a = initialRegion(kCentre + Vec2{3.0, 1.0}, 900.0, 32), b = a;
  const FitReport ra = fitRegion(a, gamma, kPi * kR0 * kR0, s), rb = fitRegion(b, gamma, kPi * kR0 * kR0, s);
  ASSERT_EQ(a.points.size(), b.points.size());
  EXPECT_EQ(std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(Vec2)), 0);
  EXPECT_EQ(std::memcmp(&ra.energy, &rb.energy, sizeof(double)), 0);
  EXPECT_EQ(ra.iterations, rb.iterations);
}

TEST(SkeletonFitting, BadInputsNameTheirField) {
  const FieldSampler gamma = coastField();
  const Skeleton curve = initialCurve({40.0, 40.0}, {1.0, 0.0}, 10.0, 8);
  const Skeleton region = initialRegion({40.0, 40.0}, 100.0, 8);
  const auto fitC = [&](double target, const FitSettings& s, Skeleton c) {
    return [=, &gamma]() mutable { fitCurve(c, gamma, target, s); };
  };
  const auto fitR = [&](double target, const FitSettings& s, Skeleton r) {
    return [=, &gamma]() mutable { fitRegion(r, gamma, target, s); };
  };
  EXPECT_EQ(fieldOf(fitC(0.0, {}, curve)), "target_length");
  EXPECT_EQ(fieldOf(fitC(NAN, {}, curve)), "target_length");
  EXPECT_EQ(fieldOf(fitR(-1.0, {}, region)), "target_area");
  EXPECT_EQ(fieldOf(fitC(10.0, {.iterations = -1}, curve)), "settings.iterations");
  EXPECT_EQ(fieldOf(fitC(10.0, {.samples = 2}, curve)), "settings.samples");
  EXPECT_EQ(fieldOf(fitC(10.0, {.tolerance = 0.0}, curve)), "settings.tolerance");
  EXPECT_EQ(fieldOf(fitR(10.0, {.alphaShape = -1.0}, region)), "settings.alpha_shape");
  EXPECT_EQ(fieldOf(fitC(10.0, {}, region)), "skeleton");  // a region is not a curve
  EXPECT_EQ(fieldOf(fitC(10.0, {}, Skeleton{SkeletonKind::Curve, {{1.0, 1.0}, {1.0, 1.0}}})), "skeleton");
  EXPECT_EQ(fieldOf(fitR(10.0, {}, Skeleton{SkeletonKind::Region, {{0.0, 0.0}, {4.0, 4.0}, {4.0, 0.0}, {0.0, 4.0}}})),
            "skeleton");
  Vec2 p{NAN, 1.0};
  EXPECT_EQ(fieldOf([&] { fitPoint(p, gamma); }), "point");
  Vec2 q{1.0, 1.0};
  EXPECT_EQ(fieldOf([&] { fitPoint(q, gamma, {.step = -1.0}); }), "settings.step");
  EXPECT_EQ(fieldOf([] { initialCurve({0.0, 0.0}, {0.0, 0.0}, 1.0, 4); }), "direction");
  EXPECT_EQ(fieldOf([] { initialRegion({0.0, 0.0}, 0.0, 8); }), "area");
  GridGeometry thin;
  thin.nx = 1;
  thin.ny = 5;
  EXPECT_EQ(fieldOf([&] { FieldSampler f{Grid<double>(thin)}; }), "field");
  GridGeometry g;
  g.nx = g.ny = 3;
  Grid<double> holed(g);
  holed(1, 1) = NAN;
  EXPECT_EQ(fieldOf([&] { FieldSampler f{holed}; }), "field");
}
