// Island engine against the closed forms of thesis §2.4 (eq. 2.1-2.7).
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <numbers>

#include "atoll/core/Error.h"
#include "atoll/island/CoralReef.h"
#include "atoll/island/IslandGenerator.h"
#include "atoll/island/RadialLayout.h"
#include "atoll/island/WindField.h"

using namespace Atoll;
using namespace Atoll::island;

namespace {

constexpr double kRadii[kRingCount] = {100.0, 150.0, 300.0, 350.0, 500.0};

std::vector<Vec2> circle(Vec2 c, double r, int n, bool clockwise = false, double jitter = 0.0) {
  std::vector<Vec2> pts;
  for (int i = 0; i < n; ++i) {
    // uneven spacing when jitter > 0, as a hand-drawn stroke
    const double u = (i + jitter * std::sin(2.3 * i)) / n;
    const double t = (clockwise ? -1.0 : 1.0) * 2.0 * std::numbers::pi * u;
    pts.push_back({c.x + r * std::cos(t), c.y + r * std::sin(t)});
  }
  return pts;
}

// A circular island: concentric rings, linear profile z = 100 - 0.5 r, no coral, no subsidence.
IslandSketch circularSketch(int n = 129) {
  IslandSketch s;
  for (int k = 0; k < kRingCount; ++k) s.rings[k].points = circle({0, 0}, kRadii[k], 720);
  s.center = Vec2{0, 0};
  s.profile = {{0, 100}, {1000, -400}};
  s.subsidence = 0.0;
  s.coral.enabled = false;
  s.grid.nx = s.grid.ny = n;
  s.grid.size = Vec2{1200, 1200};
  s.grid.center = Vec2{0, 0};
  return s;
}

// Independent eq. 2.1 for concentric rings.
double xtildeCircle(double r) {
  double inner = 0.0;
  for (int i = 0; i < kRingCount; ++i) {
    if (r < kRadii[i]) return i + (r - inner) / (kRadii[i] - inner);
    inner = kRadii[i];
  }
  return kRingCount + (r - kRadii[4]) / (kRadii[4] - kRadii[3]);
}

// A 720-gon's radius is up to r (1 - cos(pi / 720)) ~ 1e-5 r less than the circle's between
// vertices: tolerances below are that sagitta plus float rounding.
constexpr double kSagitta = 500.0 * (1.0 - 0.99999048);

}  // namespace

TEST(PiecewiseDistance, BoundaryIsItsIndex) {
  IslandSketch s = circularSketch();
  const RadialLayout layout = RadialLayout::fromRings(s.rings, {0, 0});
  for (int k = 0; k < kRingCount; ++k)
    for (double theta : {0.1, 1.3, 2.9, 4.4, 6.0}) {
      const double r = layout.radius(k, theta);
      EXPECT_NEAR(layout.xtilde({r * std::cos(theta), r * std::sin(theta)}), k + 1.0, 1e-7) << "ring " << k;
    }
  EXPECT_NEAR(layout.xtilde({0, 0}), 0.0, 1e-12);
}

TEST(PiecewiseDistance, MatchesEquation21) {
  const double radii[3] = {10.0, 30.0, 35.0};
  EXPECT_DOUBLE_EQ(piecewiseDistance(5.0, radii, 3), 0.5);
  EXPECT_DOUBLE_EQ(piecewiseDistance(20.0, radii, 3), 1.5);
  EXPECT_DOUBLE_EQ(piecewiseDistance(32.5, radii, 3), 2.5);
  EXPECT_DOUBLE_EQ(piecewiseDistance(40.0, radii, 3), 4.0);  // beyond: last band's width continues
}

TEST(Island, CircularSketchWithLinearProfileIsTheProfileExactly) {
  const IslandSketch s = circularSketch();
  const IslandFields f = generateIsland(s);
  const GridGeometry& g = f.height.geometry();
  for (int j = 0; j < g.ny; j += 3)
    for (int i = 0; i < g.nx; i += 3) {
      const double r = length(g.position(i, j));
      // h(p) = h_profile(x~(|p|)) = 100 - 0.5 |p| for a linear profile (eq. 2.2)
      ASSERT_NEAR(f.height(i, j), 100.0 - 0.5 * r, 2e-4 + 1e-5 * r) << i << "," << j;
      ASSERT_NEAR(f.xtilde(i, j), xtildeCircle(r), 1e-4 + kSagitta / 50.0) << i << "," << j;
    }
}

TEST(Island, RingOrientationAndSpacingDoNotMatter) {
  IslandSketch a = circularSketch(65), b = circularSketch(65);
  for (int k = 0; k < kRingCount; ++k) b.rings[k].points = circle({0, 0}, kRadii[k], 720, true, 0.4);
  const IslandFields fa = generateIsland(a), fb = generateIsland(b);
  for (std::size_t k = 0; k < fa.height.size(); ++k) ASSERT_NEAR(fa.height.data()[k], fb.height.data()[k], 0.05);
}

TEST(Island, LabelsStayConsistentWithHeightsAfterWarping) {
  IslandSketch s = circularSketch(96);
  s.profile = {{0, 100}, {90, 40}, {140, 0}, {200, -3}, {320, -1}, {400, -60}, {700, -300}};
  s.wind.push_back({{{-400, 80}, {0, 120}, {400, 60}}, 60.0, 50.0});
  s.resistance = {0.1, 0.0, 0.0, 0.2, 0.5, 0.9};
  const IslandFields f = generateIsland(s);
  // Rebuild h_profile over x~ independently: knots at the profile points' x~ and at integer x~.
  auto hOfXtilde = [](double xt) {
    // the profile is linear in r within each band, so evaluate r(x~) then z(r)
    double r;
    const int i = std::min(static_cast<int>(std::floor(xt)), kRingCount);
    const double inner = i == 0 ? 0.0 : kRadii[std::min(i, kRingCount) - 1];
    if (i < kRingCount) {
      r = inner + (xt - i) * (kRadii[i] - inner);
    } else {
      r = kRadii[4] + (xt - kRingCount) * (kRadii[4] - kRadii[3]);
    }
    const double rs[] = {0, 90, 140, 200, 320, 400, 700};
    const double zs[] = {100, 40, 0, -3, -1, -60, -300};
    if (r >= 700) return -300.0;
    int k = 0;
    while (rs[k + 1] < r) ++k;
    return zs[k] + (r - rs[k]) / (rs[k + 1] - rs[k]) * (zs[k + 1] - zs[k]);
  };
  int warpedLand = 0;
  for (int j = 0; j < f.height.ny(); ++j)
    for (int i = 0; i < f.height.nx(); ++i) {
      const double xt = f.xtilde(i, j);
      const int band = std::min(static_cast<int>(xt), 5);
      const int expected[] = {0, 1, 2, -1, 5, 6};
      if (band == 3) {  // back reef or crest, split by crest_start
        EXPECT_EQ(f.regions(i, j), xt - 3.0 < s.coral.crestStart ? 3 : 4);
      } else {
        ASSERT_EQ(f.regions(i, j), expected[band]) << "x~ = " << xt;
      }
      ASSERT_NEAR(f.height(i, j), hOfXtilde(xt), 0.05 + 0.5 * kSagitta);
      const double r = length(f.height.geometry().position(i, j));
      if (f.regions(i, j) == 0 && r > kRadii[0]) ++warpedLand;
    }
  EXPECT_GT(warpedLand, 0) << "the wind should have pushed some of the island outside its drawn ring";
}

TEST(Wind, Equation23OnAStraightStroke) {
  const double sigma = 40.0, strength = 25.0;
  GridGeometry g{200, 200, {-500, -500}, {5, 5}};
  const WindField w({{{{-800, 0}, {-200, 0}, {300, 0}, {800, 0}}, sigma, strength}}, g);
  for (double d : {0.0, 20.0, 40.0, 80.0, 120.0}) {
    const Vec2 phi = w.exactDisplacement({37.0, d});
    const double expected = strength * std::exp(-d * d / (2 * sigma * sigma));
    EXPECT_NEAR(phi.x, expected, 1e-6 * strength) << "d = " << d;
    EXPECT_NEAR(phi.y, 0.0, 1e-9);
    const Vec2 raster = w.displacement({37.0, d});
    EXPECT_NEAR(raster.x, expected, 0.01 * strength);
    EXPECT_NEAR(raster.y, 0.0, 1e-6 * strength);
  }
  EXPECT_NEAR(length(w.displacement({0, 400})), 0.0, 1e-9);  // beyond 4.5 sigma: nothing
}

namespace {
// x positions where row j of the height grid crosses zero (the coastline), left and right.
std::pair<double, double> coastCrossings(const IslandFields& f, int j) {
  const GridGeometry& g = f.height.geometry();
  double left = NAN, right = NAN;
  for (int i = 0; i + 1 < g.nx; ++i) {
    const double a = f.height(i, j), b = f.height(i + 1, j);
    if ((a < 0) != (b < 0)) {
      const double x = g.position(i, j).x + g.cellSize.x * a / (a - b);
      if (std::isnan(left))
        left = x;
      else
        right = x;
    }
  }
  return {left, right};
}
}  // namespace

TEST(Wind, MovesTheCoastlineAlongTheStrokeWithGaussianFalloff) {
  IslandSketch calm = circularSketch(801);
  calm.profile = {{0, 50}, {100, 0}, {800, -350}};  // coast at r = 100
  calm.grid.size = Vec2{400, 400};
  calm.resistance = {0, 0, 0, 0, 0, 0};
  const double sigma = 30.0, strength = 12.0, y0 = 80.0;
  IslandSketch windy = calm;
  windy.wind.push_back({{{-600, y0}, {0, y0}, {600, y0}}, sigma, strength});
  const IslandFields a = generateIsland(calm), b = generateIsland(windy);
  const GridGeometry& g = a.height.geometry();
  for (double dy : {0.0, -15.0, -30.0, -45.0, -60.0}) {
    const int j = static_cast<int>(std::lround((y0 + dy - g.origin.y) / g.cellSize.y));
    const double y = g.position(0, j).y;
    const auto [l0, r0] = coastCrossings(a, j);
    const auto [l1, r1] = coastCrossings(b, j);
    const double expected = strength * std::exp(-(y - y0) * (y - y0) / (2 * sigma * sigma));
    EXPECT_NEAR(l1 - l0, expected, 0.03 * strength) << "row y = " << y;
    EXPECT_NEAR(r1 - r0, expected, 0.03 * strength) << "row y = " << y;
  }
  // Not across: the northernmost coastline point stays at the same y.
  auto northmost = [&](const IslandFields& f) {
    for (int j = g.ny - 1; j >= 0; --j)
      for (int i = 0; i < g.nx; ++i)
        if (f.height(i, j) > 0) return g.position(i, j).y;
    return -1e9;
  };
  EXPECT_NEAR(northmost(b), northmost(a), 1.5 * g.cellSize.y);
}

TEST(Wind, FullResistanceMeansNoDisplacement) {
  IslandSketch calm = circularSketch(80);
  IslandSketch windy = calm;
  windy.resistance = {1, 1, 1, 1, 1, 1};
  windy.wind.push_back({{{-600, 120}, {0, 140}, {600, 100}}, 80.0, 60.0});
  const IslandFields a = generateIsland(calm), b = generateIsland(windy);
  ASSERT_EQ(a.height.values(), b.height.values());
  ASSERT_EQ(a.regions.values(), b.regions.values());
}

TEST(Subsidence, LambdaZeroAndOne) {
  IslandSketch s = circularSketch(40);
  s.waterLevel = 2.0;
  const IslandFields h0 = generateIsland(s);
  s.subsidence = 1.0;
  const IslandFields h1 = generateIsland(s);
  s.subsidence = 0.25;
  const IslandFields hq = generateIsland(s);
  for (std::size_t k = 0; k < h0.height.size(); ++k) {
    EXPECT_FLOAT_EQ(h1.height.data()[k], 2.0f);  // lambda = 1: all sunk to the datum (eq. 2.6)
    EXPECT_NEAR(hq.height.data()[k], 2.0 + 0.75 * (h0.height.data()[k] - 2.0), 1e-4);
  }
}

TEST(SmoothMax, Equation27) {
  EXPECT_DOUBLE_EQ(smoothMax(1.0, 1.0, 3.0), 1.0);
  EXPECT_NEAR(smoothMax(1.0, 3.0, 1.0), 1.0 + 2.0 / (1.0 + std::exp(-2.0)), 1e-15);
  for (double k : {10.0, 100.0, 1000.0}) {
    EXPECT_NEAR(smoothMax(1.0, 3.0, k), 3.0, 3.0 * std::exp(-2.0 * k) + 1e-12);
    EXPECT_NEAR(smoothMax(3.0, 1.0, k), 3.0, 3.0 * std::exp(-2.0 * k) + 1e-12);
  }
  EXPECT_DOUBLE_EQ(smoothMax(0.0, -1e6, 1.0), 0.0);  // no overflow
}

TEST(Coral, KeepsUpWithTheWaterLevelWithinThePhoticZone) {
  IslandSketch s = circularSketch(160);
  s.coral.enabled = true;
  s.coral.smoothness = 4.0;
  s.subsidence = 0.9;
  s.profile = {{0, 300}, {100, 5}, {150, -2}, {300, -10}, {350, -5}, {500, -200}, {800, -600}};
  const IslandFields f = generateIsland(s);
  double crestSum = 0.0;
  int crest = 0;
  for (std::size_t k = 0; k < f.height.size(); ++k) {
    if (f.regions.data()[k] == static_cast<int>(Region::ReefCrest)) {
      crestSum += f.height.data()[k];
      ++crest;
    }
    if (f.coral.data()[k] > 0.01f) {
      EXPECT_GE(f.height.data()[k], -s.coral.photicDepth - 0.5);
    }
    const auto region = static_cast<Region>(f.regions.data()[k]);
    if (region == Region::Island || region == Region::Abyss) {
      EXPECT_EQ(f.coral.data()[k], 0.0f);
    }
  }
  ASSERT_GT(crest, 0);
  EXPECT_NEAR(crestSum / crest, -s.coral.crestDepth, 0.3);
}

TEST(Island, DeterministicWhateverTheThreadCount) {
  IslandSketch s = circularSketch(200);
  s.coral.enabled = true;
  s.subsidence = 0.4;
  s.wind.push_back({{{-600, 120}, {0, 140}, {600, 100}}, 80.0, 60.0});
  IslandFields one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = generateIsland(s);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = generateIsland(s);
  }
  EXPECT_EQ(one.height.values(), two.height.values());
  EXPECT_EQ(one.regions.values(), two.regions.values());
}

namespace {
std::string errorOf(const IslandSketch& s) {
  try {
    generateIsland(s);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(IslandErrors, NameTheFieldAndTheProblem) {
  IslandSketch s = circularSketch(16);
  s.rings[1].points.resize(100);  // a quarter of the beach ring, ends far apart
  s.rings[1].closed = false;
  EXPECT_NE(errorOf(s).find("rings[1] ('beach'): ring is open"), std::string::npos) << errorOf(s);

  s = circularSketch(16);
  s.rings[2].points = circle({0, 0}, 120.0, 100);  // inside the beach ring
  EXPECT_NE(errorOf(s).find("('lagoon'): ring crosses or lies inside ring 'beach'"), std::string::npos) << errorOf(s);

  s = circularSketch(16);
  s.center = Vec2{5000, 0};
  EXPECT_NE(errorOf(s).find("is not inside this ring"), std::string::npos) << errorOf(s);

  s = circularSketch(16);
  s.profile = {{0, 10}, {100, 0}, {50, -5}, {200, -10}};
  EXPECT_NE(errorOf(s).find("island.profile.points[2]: goes backwards at point 2"), std::string::npos) << errorOf(s);

  s = circularSketch(16);
  s.rings[3].points[7].x = NAN;
  EXPECT_NE(errorOf(s).find("island.rings[3].points[7][0]: must be a finite number, got nan"), std::string::npos) << errorOf(s);

  s = circularSketch(16);
  s.grid.nx = 100000;
  EXPECT_NE(errorOf(s).find("island.grid.resolution"), std::string::npos);

  s = circularSketch(16);
  s.subsidence = 1.5;
  EXPECT_NE(errorOf(s).find("island.subsidence: must be in [0, 1]"), std::string::npos);

  // A reef depth beyond the photic depth: the message names both, either may be the one changed.
  s = circularSketch(16);
  s.coral.photicDepth = 0.0;
  EXPECT_NE(errorOf(s).find("island.coral.crest_depth: must be in [0, 0], the island.coral.photic_depth"), std::string::npos)
      << errorOf(s);
  s = circularSketch(16);
  s.coral.lagoonDepth = 45.0;
  EXPECT_NE(errorOf(s).find("island.coral.lagoon_depth: must be in [0, 30], the island.coral.photic_depth"), std::string::npos)
      << errorOf(s);

  s = circularSketch(16);
  s.rings[0].points.clear();
  EXPECT_NE(errorOf(s).find("island.rings[0].points: ring 'island' needs"), std::string::npos) << errorOf(s);

  s = circularSketch(16);
  s.wind.push_back({{{0, 0}}, 10, 10});
  EXPECT_NE(errorOf(s).find("island.wind[0]"), std::string::npos);
}

TEST(Island, CancelStopsTheJob) {
  JobControl job;
  job.cancel();
  EXPECT_THROW(generateIsland(circularSketch(64), &job), Cancelled);
}
