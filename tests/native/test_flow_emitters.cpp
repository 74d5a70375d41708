// Flow fields (eq. 5.10's v_fluid) and particle emitters against closed forms and invariants:
// Table 5.1's meander field, eq. 2.3 on a straight stroke, trilinear exactness on linear fields,
// Desertscape's warp on planes and ridges, stable fluids' invariants, emitters' contracts.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <numbers>
#include <random>

#include "atoll/core/Error.h"
#include "atoll/erosion/Emitters.h"
#include "atoll/flow/FlowFields.h"
#include "atoll/terrain/ImplicitTerrain.h"

using namespace Atoll;
using namespace Atoll::erosion;
using namespace Atoll::flow;
using terrain::ImplicitTerrain;
using terrain::Sdf;

namespace {

template <class F>
std::string errorField(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.field();
  }
  return "no error";
}

Grid<float> heightGrid(int n, double cell, Vec2 origin, const std::function<double(double, double)>& h) {
  Grid<float> g(GridGeometry{n, n, origin, {cell, cell}});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const Vec2 p = g.geometry().position(i, j);
      g(i, j) = static_cast<float>(h(p.x, p.y));
    }
  return g;
}

// Largest |divergence| * h over fluid cells, from the face velocities [m/s].
double maxNetOutflow(const StableFluids& s) {
  const auto& u = s.faceVelocityX();
  const auto& v = s.faceVelocityY();
  const auto& w = s.faceVelocityZ();
  const auto& solid = s.solidCells();
  const Grid3Geometry& g = solid.geometry();
  double worst = 0.0;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i)
        if (!solid(i, j, k))
          worst =
              std::max(worst, std::abs(u(i + 1, j, k) - u(i, j, k) + v(i, j + 1, k) - v(i, j, k) + w(i, j, k + 1) - w(i, j, k)));
  return worst;
}

Grid3Geometry cells(int nx, int ny, int nz, double h) {
  Grid3Geometry g;
  g.nx = nx;
  g.ny = ny;
  g.nz = nz;
  g.voxelSize = h;
  g.origin = Vec3(0.5 * h);  // cell (i, j, k) spans [i h, (i + 1) h]
  return g;
}

// A spherical island: ground ball of radius 20 centred 5 m below the water level z = 0.
ImplicitTerrain island() {
  return ImplicitTerrain(Sdf::sphere(Vec3(0, 0, -5), 20.0), Box3{Vec3(-40, -40, -30), Vec3(40, 40, 30)});
}

}  // namespace

// ------------------------------------------------------------------------------------------------
// Flow fields

TEST(MeanderFlow, EqualsTheClosedForm) {
  const MeanderFlow table;  // Table 5.1: (0, sin(x), 0)
  const MeanderFlow scaled(0.2, 3.0);
  for (double x : {-7.3, 0.0, 0.5, 2.0, 31.0}) {
    EXPECT_EQ(table.velocity(Vec3(x, 4.0, -2.0)), Vec3(0.0, std::sin(x), 0.0));
    EXPECT_EQ(scaled.velocity(Vec3(x, 1.0, 9.0)), Vec3(0.0, 3.0 * std::sin(0.2 * x), 0.0));
  }
  EXPECT_EQ(errorField([] { MeanderFlow(std::nan(""), 1.0); }), "wavenumber");
  EXPECT_EQ(errorField([] { MeanderFlow(1.0, INFINITY); }), "speed");
}

TEST(StrokeFlow, StraightStrokeHasTheGaussianProfileAndItsDirection) {
  const double sigma = 4.0, speed = 2.0;
  FlowStroke s;
  s.points = {Vec3(-60, 0, 10), Vec3(-10, 0, 10), Vec3(60, 0, 10)};  // uneven spacing, still straight
  s.speed = speed;
  s.sigma = sigma;
  const Box3 region{Vec3(-30, -20, 0), Vec3(30, 20, 20)};
  const StrokeFlow flow({s}, region);
  for (double y : {0.0, 1.0, 3.0, 6.0, 9.0}) {
    const double expected = speed * std::exp(-y * y / (2 * sigma * sigma));
    const Vec3 exact = flow.exactVelocity(Vec3(5.0, y, 10.0));
    EXPECT_NEAR(exact.x, expected, 1e-9);
    EXPECT_NEAR(exact.y, 0.0, 1e-9);
    EXPECT_NEAR(exact.z, 0.0, 1e-9);
    const Vec3 raster = flow.velocity(Vec3(5.3, y + 0.17, 10.0));
    EXPECT_NEAR(raster.x, speed * std::exp(-(y + 0.17) * (y + 0.17) / (2 * sigma * sigma)), 0.01 * speed);
    // Isotropic: the same profile vertically.
    EXPECT_NEAR(flow.exactVelocity(Vec3(0.0, 0.0, 10.0 + y)).x, expected, 1e-9);
  }
  EXPECT_EQ(flow.exactVelocity(Vec3(0, 4.6 * sigma, 10)), Vec3(0.0));  // beyond the 4.5 sigma cut
  // Outside the region: the exact formula.
  EXPECT_EQ(flow.velocity(Vec3(45.0, 2.0, 10.0)), flow.exactVelocity(Vec3(45.0, 2.0, 10.0)));

  FlowStroke reversed = s;
  std::reverse(reversed.points.begin(), reversed.points.end());
  EXPECT_NEAR(StrokeFlow({reversed}, region).exactVelocity(Vec3(0, 2, 10)).x, -speed * std::exp(-4.0 / 32.0), 1e-9);
}

TEST(StrokeFlow, PlanarStrokeAtAHeightWithItsOwnVerticalWidth) {
  const FlowStroke s = planarStroke({{0, -50}, {0, 50}}, 3.0, 1.5, 6.0, 1.0);  // a current along +Y at z = 3
  const StrokeFlow flow({s}, Box3{Vec3(-20, -20, -5), Vec3(20, 20, 10)});
  const Vec3 v = flow.exactVelocity(Vec3(2.0, 0.0, 3.5));
  const double expected = 1.5 * std::exp(-4.0 / (2 * 36.0) - 0.25 / 2.0);
  EXPECT_NEAR(v.y, expected, 1e-9);
  EXPECT_NEAR(v.x, 0.0, 1e-12);
  EXPECT_NEAR(flow.velocity(Vec3(2.0, 0.0, 3.5)).y, expected, 0.01);
  EXPECT_LT(flow.exactVelocity(Vec3(0.0, 0.0, 8.0)).y, 1e-5);  // 5 vertical widths away
}

TEST(StrokeFlow, BadStrokesThrowNamingTheField) {
  const Box3 r{Vec3(0.0), Vec3(1.0)};
  FlowStroke ok;
  ok.points = {Vec3(0.0), Vec3(1.0)};
  FlowStroke one = ok;
  one.points = {Vec3(0.0), Vec3(0.0)};
  EXPECT_EQ(errorField([&] { StrokeFlow({ok, one}, r); }), "strokes[1].points");
  FlowStroke sig = ok;
  sig.sigma = -1;
  EXPECT_EQ(errorField([&] { StrokeFlow({sig}, r); }), "strokes[0].width");
  sig.sigma = std::nan("");
  EXPECT_EQ(errorField([&] { StrokeFlow({sig}, r); }), "strokes[0].width");
  FlowStroke zs = ok;
  zs.verticalSigma = -2;
  EXPECT_EQ(errorField([&] { StrokeFlow({zs}, r); }), "strokes[0].vertical_width");
  EXPECT_EQ(errorField([&] { StrokeFlow({ok}, Box3{Vec3(0.0), Vec3(0.0)}); }), "region");
  EXPECT_EQ(StrokeFlow({}, r).velocity(Vec3(0.5)), Vec3(0.0));
}

TEST(StrokeFlow, RastersAreTheSameWhateverTheThreadCount) {
  FlowStroke s;
  s.points = {Vec3(-20, -10, 2), Vec3(0, 5, 6), Vec3(15, -3, 4), Vec3(25, 12, 8)};
  s.sigma = 3.0;
  s.verticalSigma = 1.5;
  const Box3 region{Vec3(-30, -20, 0), Vec3(30, 20, 10)};
  const Grid<float> hills =
      heightGrid(64, 8.0, {0, 0}, [](double x, double y) { return 30.0 * std::sin(x / 70.0) * std::cos(y / 50.0); });
  std::vector<Vec3> one, two;
  for (int threads : {1, 2}) {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, threads);
    const StrokeFlow flow({s}, region);
    const TerrainWindFlow wind(hills);
    std::vector<Vec3>& out = threads == 1 ? one : two;
    for (int n = 0; n < 200; ++n) {
      const Vec3 p(-29.0 + 0.29 * n, -19.0 + 0.19 * n, 0.05 * n);
      out.push_back(flow.velocity(p));
      out.push_back(wind.velocity(p * 8.0));
    }
  }
  EXPECT_EQ(one, two);
}

TEST(GridFlow, TrilinearIsExactOnALinearField) {
  auto linear = [](const Vec3& p) {
    return Vec3(0.5 + 2.0 * p.x - 1.0 * p.y + 0.25 * p.z, -3.0 + 0.5 * p.x + 4.0 * p.z, 1.0 - p.x + 0.75 * p.y - 2.0 * p.z);
  };
  Grid3Geometry g;
  g.nx = 5;
  g.ny = 6;
  g.nz = 7;
  g.origin = Vec3(1.0, 2.0, 3.0);
  g.voxelSize = 0.5;
  Grid3<Vec3> samples(g);
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) samples(i, j, k) = linear(g.position(i, j, k));
  const GridFlow clamp(samples, OutsideGrid::Clamp), zero(samples, OutsideGrid::Zero);
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> ux(1.0, 3.0), uy(2.0, 4.5), uz(3.0, 6.0);
  for (int n = 0; n < 500; ++n) {
    const Vec3 p(ux(gen), uy(gen), uz(gen));
    const Vec3 v = clamp.velocity(p), e = linear(p);
    EXPECT_NEAR(v.x, e.x, 1e-12);
    EXPECT_NEAR(v.y, e.y, 1e-12);
    EXPECT_NEAR(v.z, e.z, 1e-12);
    EXPECT_EQ(zero.velocity(p), v);
  }
  const Vec3 outside(0.0, 3.0, 4.0);
  EXPECT_EQ(zero.velocity(outside), Vec3(0.0));
  const Vec3 c = clamp.velocity(outside), e = linear(Vec3(1.0, 3.0, 4.0));
  EXPECT_NEAR(glm::length(c - e), 0.0, 1e-12);

  EXPECT_EQ(errorField([] { GridFlow(Grid3<Vec3>()); }), "grid");
  Grid3<Vec3> bad(g);
  bad(1, 1, 1).y = std::nan("");
  EXPECT_EQ(errorField([&] { GridFlow{bad}; }), "grid");
  Grid3Geometry badSize = g;
  badSize.voxelSize = 0.0;
  EXPECT_EQ(errorField([&] { GridFlow(Grid3<Vec3>(badSize)); }), "grid.voxelSize");
}

TEST(TerrainWindFlow, FlatGroundGivesThePrevailingWind) {
  TerrainWindParams p;
  p.prevailingWind = {6.0, -2.0};
  const TerrainWindFlow flat(heightGrid(32, 10.0, {0, 0}, [](double, double) { return 0.0; }), p);
  for (const Vec3& q : {Vec3(5, 5, 3), Vec3(150, 200, 40), Vec3(-100, 500, 0)}) {
    const Vec3 v = flat.velocity(q);
    EXPECT_NEAR(v.x, 6.0, 1e-12);
    EXPECT_NEAR(v.y, -2.0, 1e-12);
    EXPECT_EQ(v.z, 0.0);
  }
  // Flat ground 100 m above the reference: Venturi speed-up 1 + 0.005 * 100.
  const TerrainWindFlow high(heightGrid(32, 10.0, {0, 0}, [](double, double) { return 100.0; }), p);
  const Vec3 v = high.velocity(Vec3(100, 100, 120));
  EXPECT_NEAR(v.x, 6.0 * 1.5, 1e-9);
  EXPECT_NEAR(v.y, -2.0 * 1.5, 1e-9);
}

TEST(TerrainWindFlow, RocksFarSmallerThanTheScalesBarelyTurnIt) {
  // A 3 m rock on a 20 m tile: smoothed over 100 m and 25 m (sigma), its slope is about
  // height * width^2 / sigma^3 -- the wind keeps its direction. The kernels are many times
  // wider than the grid: the clamped borders count once with their summed weight.
  const Grid<float> rock =
      heightGrid(100, 0.2, {0, 0}, [](double x, double y) { return std::hypot(x - 10.0, y - 10.0) < 1.5 ? 3.0 : 0.0; });
  TerrainWindParams p;
  p.prevailingWind = {8.0, 0.0};
  p.venturi = 0.0;
  const TerrainWindFlow wind(rock, p);
  for (const Vec3& q : {Vec3(8.0, 10.5, 1.0), Vec3(12.0, 9.0, 1.0), Vec3(10.0, 12.0, 1.0)}) {
    const Vec3 v = wind.velocity(q);
    EXPECT_NEAR(glm::length(v), 8.0, 1e-9);
    EXPECT_LT(std::abs(v.y), 0.05 * 8.0) << q.x << "," << q.y;  // turned by less than 3 degrees
  }
  // The same rock with metre scales turns the wind around it.
  p.scales = {{2.0, 0.8, 30.0}, {0.5, 0.2, 5.0}};
  const TerrainWindFlow small(rock, p);
  EXPECT_GT(std::abs(small.velocity(Vec3(8.8, 10.8, 1.0)).y), 0.3 * 8.0);
}

TEST(TerrainWindFlow, InclinedPlaneFollowsTheFormula) {
  // On a plane the smoothed heights are the plane (far from the border), so every scale sees
  // grad = (sx, sy) and W has a closed form.
  const double sx = 0.03, sy = 0.04;  // |grad| = 0.05
  const Grid<float> plane = heightGrid(121, 10.0, {-600, -600}, [&](double x, double y) { return sx * x + sy * y; });
  TerrainWindParams p;
  p.prevailingWind = {8.0, 0.0};
  p.venturi = 0.002;
  p.preserveSpeed = false;
  const TerrainWindFlow raw(plane, p);
  p.preserveSpeed = true;
  const TerrainWindFlow kept(plane, p);
  const Vec3 q(0.0, 0.0, 0.0);  // height 0 there: no Venturi
  const Vec2 a = p.prevailingWind;
  const double alpha = 0.05;
  Vec2 perp{-sy, sx};  // (-0.04, 0.03): dot with +X wind < 0, so flipped
  if (dot(perp, a) < 0) perp = perp * -1.0;
  Vec2 expected;
  for (const WindScale& s : p.scales) expected += (a * (1 - alpha) + perp * (alpha * s.deviation * length(a))) * s.weight;
  const Vec3 w = raw.velocity(q);
  EXPECT_NEAR(w.x, expected.x, 1e-4);
  EXPECT_NEAR(w.y, expected.y, 1e-4);
  EXPECT_GT(w.x, 0.0);  // sign checks: turned to -Y (along the contour, downwind), still going +X
  EXPECT_LT(w.y, 0.0);
  const Vec3 k = kept.velocity(q);
  EXPECT_NEAR(glm::length(k), 8.0, 1e-9);
  EXPECT_NEAR(k.x / glm::length(k), expected.x / length(expected), 1e-5);
  // Away from height 0 the Venturi factor scales the speed.
  const Vec3 up = kept.velocity(Vec3(300.0, 0.0, 0.0));  // height 9 m
  EXPECT_NEAR(glm::length(up), 8.0 * (1 + 0.002 * 9.0), 1e-3);
}

TEST(TerrainWindFlow, ObliqueRidgeTurnsTheWindAlongIt) {
  // A ridge whose crest runs along (1, 1): an east wind is turned towards +Y on both flanks, not
  // at the crest (zero gradient by symmetry) and not far away.
  const Grid<float> ridge = heightGrid(161, 5.0, {-400, -400}, [](double x, double y) {
    const double d = (x - y) / std::sqrt(2.0);  // signed distance to the crest line
    return 60.0 * std::exp(-d * d / (2 * 60.0 * 60.0));
  });
  TerrainWindParams p;
  p.prevailingWind = {10.0, 0.0};
  p.venturi = 0.0;
  const TerrainWindFlow wind(ridge, p);
  const Vec3 windward = wind.velocity(Vec3(-40, 45, 0));  // a sample, d = -60.1 m
  const Vec3 leeward = wind.velocity(Vec3(45, -40, 0));   // d = +60.1 m
  const Vec3 crest = wind.velocity(Vec3(0, 0, 0));
  EXPECT_GT(windward.y, 1.0);
  EXPECT_GT(leeward.y, 1.0);
  EXPECT_NEAR(crest.y, 0.0, 1e-6);
  EXPECT_NEAR(crest.x, 10.0, 1e-6);
  for (const Vec3& v : {windward, leeward}) EXPECT_NEAR(glm::length(v), 10.0, 1e-9);
  const Vec3 far = wind.velocity(Vec3(-380, 380, 0));  // d ~ -537 m: nearly flat
  EXPECT_LT(std::abs(far.y), 0.2);
  EXPECT_EQ(wind.toGrid(cells(4, 4, 3, 10.0))(2, 1, 2), wind.velocity(cells(4, 4, 3, 10.0).position(2, 1, 0)));
}

TEST(TerrainWindFlow, BadParametersThrowNamingTheField) {
  const Grid<float> flat = heightGrid(8, 1.0, {0, 0}, [](double, double) { return 0.0; });
  TerrainWindParams p;
  p.venturi = -1;
  EXPECT_EQ(errorField([&] { TerrainWindFlow(flat, p); }), "venturi");
  p = {};
  p.scales[1].radius = -5;
  EXPECT_EQ(errorField([&] { TerrainWindFlow(flat, p); }), "scales[1].radius");
  p = {};
  p.scales.clear();
  EXPECT_EQ(errorField([&] { TerrainWindFlow(flat, p); }), "scales");
  p = {};
  p.prevailingWind = {std::nan(""), 0};
  EXPECT_EQ(errorField([&] { TerrainWindFlow(flat, p); }), "speed");
  EXPECT_EQ(errorField([&] { TerrainWindFlow(Grid<float>(GridGeometry{0, 0, {}, {1, 1}})); }), "heights");
}

// ------------------------------------------------------------------------------------------------
// Stable fluids

TEST(StableFluids, UniformInflowWithoutObstaclesStaysUniform) {
  for (const Vec3 U : {Vec3(3.0, 0.0, 0.0), Vec3(-1.0, 2.5, 0.0), Vec3(2.0, 1.0, 0.0)}) {
    StableFluidsParams p;
    p.grid = cells(16, 12, 6, 2.0);
    p.inflowVelocity = U;
    p.steps = 10;
    StableFluids solver(p, [](const Vec3&) { return false; });
    const Grid3<Vec3> v = solver.run();
    for (const Vec3& x : v.values()) ASSERT_NEAR(glm::length(x - U), 0.0, 1e-12);
  }
}

TEST(StableFluids, FlowGoesAroundASolidBoxAndIsDivergenceFree) {
  StableFluidsParams p;
  p.grid = cells(48, 24, 8, 1.0);
  p.inflowVelocity = Vec3(2.0, 0.0, 0.0);
  const auto box = [](const Vec3& q) { return q.x > 20 && q.x < 28 && q.y > 8 && q.y < 16; };  // full height
  StableFluids solver(p, box);
  const Grid3<Vec3> v = solver.run();
  const double U = 2.0;
  EXPECT_LT(maxNetOutflow(solver), 1e-4 * U);  // the final projection stops at 1e-5 U
  const Grid3Geometry& g = p.grid;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i)
        if (box(g.position(i, j, k))) {
          ASSERT_EQ(v(i, j, k), Vec3(0.0));
        }
  // Beside the box (x = 24.5, y = 4.5 between the wall and the box) the flow speeds up; in front of
  // it (x = 19.5, y = 12.5) it stagnates; far downstream it recovers.
  EXPECT_GT(v(24, 4, 4).x, 1.15 * U);
  EXPECT_GT(v(24, 19, 4).x, 1.15 * U);
  EXPECT_LT(std::abs(v(19, 12, 4).x), 0.5 * U);
  // The mass flow through each cross-section equals the inflow (incompressible).
  for (int i : {5, 24, 40}) {
    double flux = 0.0;
    for (int k = 0; k < g.nz; ++k)
      for (int j = 0; j < g.ny; ++j) flux += solver.faceVelocityX()(i, j, k);
    EXPECT_NEAR(flux, U * g.ny * g.nz, 1e-2 * U * g.ny * g.nz) << "section " << i;
  }
}

TEST(StableFluids, BitIdenticalWhateverTheThreadCount) {
  StableFluidsParams p;
  p.grid = cells(32, 20, 10, 1.0);
  p.inflowVelocity = Vec3(3.0, 0.5, 0.0);
  p.steps = 8;
  const auto hill = [](const Vec3& q) { return q.z < 6.0 * std::exp(-((q.x - 14) * (q.x - 14) + (q.y - 9) * (q.y - 9)) / 30.0); };
  Grid3<Vec3> one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = solveStableFluids(p, hill);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = solveStableFluids(p, hill);
  }
  ASSERT_EQ(one.values(), two.values());
  // And it wraps into a GridFlow sampled at the cell centres.
  const GridFlow flow(one);
  EXPECT_EQ(flow.velocity(p.grid.position(3, 4, 5)), one(3, 4, 5));
}

TEST(StableFluids, SolidCellsFromATerrain) {
  const ImplicitTerrain ground(Sdf::halfSpaceBelow(2.0), Box3{Vec3(0.0), Vec3(16, 8, 8)});
  StableFluidsParams p;
  p.grid = cells(16, 8, 8, 1.0);
  p.steps = 2;
  StableFluids solver(p, ground);
  EXPECT_EQ(solver.solidCells()(3, 3, 1), 1);  // centre z = 1.5 < 2
  EXPECT_EQ(solver.solidCells()(3, 3, 2), 0);  // centre z = 2.5
  const Grid3<Vec3> v = solver.run();
  EXPECT_EQ(v(3, 3, 1), Vec3(0.0));
  EXPECT_NEAR(v(8, 4, 5).x, 5.0, 0.1);
}

TEST(StableFluids, BadParametersThrowNamingTheField) {
  const auto none = [](const Vec3&) { return false; };
  StableFluidsParams p;
  p.grid = cells(8, 8, 8, 1.0);
  StableFluidsParams q = p;
  q.grid.nx = 0;
  EXPECT_EQ(errorField([&] { StableFluids(q, none); }), "grid");
  q = p;
  q.grid.voxelSize = -1;
  EXPECT_EQ(errorField([&] { StableFluids(q, none); }), "grid.voxelSize");
  q = p;
  q.inflowVelocity = Vec3(0, 0, 1);
  EXPECT_EQ(errorField([&] { StableFluids(q, none); }), "inflow");
  q = p;
  q.inflowVelocity = Vec3(std::nan(""), 0, 0);
  EXPECT_EQ(errorField([&] { StableFluids(q, none); }), "inflow");
  q = p;
  q.pressureIterations = 0;
  EXPECT_EQ(errorField([&] { StableFluids(q, none); }), "pressureIterations");
  q = p;
  q.pressureTolerance = -1.0;
  EXPECT_EQ(errorField([&] { StableFluids(q, none); }), "pressureTolerance");
  q = p;
  q.stepTolerance = std::nan("");
  EXPECT_EQ(errorField([&] { StableFluids(q, none); }), "stepTolerance");
  q = p;
  q.steps = -1;
  EXPECT_EQ(errorField([&] { StableFluids(q, none); }), "steps");
  q = p;
  q.timeStep = std::nan("");
  EXPECT_EQ(errorField([&] { StableFluids(q, none); }), "timeStep");
}

// ------------------------------------------------------------------------------------------------
// Emitters

TEST(Emitter, SameCountersSameEmissionOtherIndexOtherEmission) {
  const ImplicitTerrain ground = island();
  RainEmitterParams rain;
  rain.area = {{-30, -30}, {30, 30}};
  const RainEmitter emitter(rain);
  const Emission a = emitter.emit(ground, 9, 2, 17), b = emitter.emit(ground, 9, 2, 17);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.velocity, b.velocity);
  EXPECT_NE(emitter.emit(ground, 9, 2, 18).position, a.position);
  EXPECT_NE(emitter.emit(ground, 9, 3, 17).position, a.position);
  EXPECT_NE(emitter.emit(ground, 10, 2, 17).position, a.position);
}

TEST(Emitter, RainFallsInsideTheRectangleAtTheAltitude) {
  const ImplicitTerrain ground = island();
  RainEmitterParams rain;
  rain.area = {{-10, 5}, {25, 12}};
  rain.altitude = 25.0;
  rain.initialVelocity = Vec3(0, 0, -1);
  const RainEmitter emitter(rain);
  for (int i = 0; i < 2000; ++i) {
    const Emission e = emitter.emit(ground, 1, 0, i);
    ASSERT_TRUE(isValidEmission(e));
    EXPECT_GE(e.position.x, -10);
    EXPECT_LT(e.position.x, 25);
    EXPECT_GE(e.position.y, 5);
    EXPECT_LT(e.position.y, 12);
    EXPECT_EQ(e.position.z, 25.0);
    EXPECT_EQ(e.velocity, Vec3(0, 0, -1));
  }
  // Default altitude: the top of the bounds.
  rain.altitude.reset();
  EXPECT_EQ(RainEmitter(rain).emit(ground, 1, 0, 0).position.z, 30.0);
}

TEST(Emitter, MaskPutsMoreDropsWhereItIsHigher) {
  const ImplicitTerrain ground = island();
  RainEmitterParams rain;
  rain.area = {{-30, -30}, {30, 30}};
  rain.altitude = 20.0;
  // Three cells along X of 20 m: weights 1, 0, 3.
  Grid<float> mask(GridGeometry{3, 1, {-20.0, 0.0}, {20.0, 60.0}});
  mask(0, 0) = 1.0f;
  mask(1, 0) = 0.0f;
  mask(2, 0) = 3.0f;
  rain.mask = mask;
  const RainEmitter emitter(rain);
  int left = 0, middle = 0, right = 0;
  const int n = 8000;
  for (int i = 0; i < n; ++i) {
    const Vec3 p = emitter.emit(ground, 4, 1, i).position;
    (p.x < -10 ? left : p.x < 10 ? middle : right)++;
  }
  EXPECT_EQ(middle, 0);
  EXPECT_NEAR(double(right) / n, 0.75, 0.02);  // 4 sigma of a binomial is 0.019
  EXPECT_NEAR(double(left) / n, 0.25, 0.02);
}

TEST(Emitter, SourceJittersInItsBallAndGivesUpInsideTheGround) {
  const ImplicitTerrain ground = island();
  SourceEmitterParams src;
  src.position = Vec3(0, 0, 20);
  src.jitterRadius = 1.5;
  src.initialVelocity = Vec3(1, 0, 0);
  const SourceEmitter emitter(src);
  for (int i = 0; i < 500; ++i) {
    const Emission e = emitter.emit(ground, 3, 0, i);
    EXPECT_LE(glm::length(e.position - src.position), 1.5 + 1e-12);
    EXPECT_EQ(e.velocity, src.initialVelocity);
  }
  src.position = Vec3(0, 0, -5);  // the island's centre
  src.jitterRadius = 0.0;
  const Emission buried = SourceEmitter(src).emit(ground, 3, 0, 0);
  EXPECT_FALSE(isValidEmission(buried));
  EXPECT_TRUE(std::isnan(buried.position.x));
}

TEST(Emitter, CoastEmissionsAreInTheWaterWithinTheBandHeadingAshore) {
  const ImplicitTerrain ground = island();
  CoastEmitterParams coast;
  coast.waterLevel = 0.0;
  coast.band = 6.0;
  coast.depth = 2.0;
  coast.speed = 2.0;
  const CoastEmitter emitter(coast);
  int valid = 0;
  for (int i = 0; i < 400; ++i) {
    const Emission e = emitter.emit(ground, 5, 2, i);
    if (!isValidEmission(e)) continue;
    ++valid;
    const Vec3& p = e.position;
    EXPECT_LT(p.z, 0.0);
    EXPECT_GE(p.z, -2.0);
    EXPECT_FALSE(ground.inside(p));
    // Shore at this height: the circle of radius sqrt(20^2 - (z + 5)^2).
    const double shore = std::sqrt(400.0 - (p.z + 5) * (p.z + 5));
    const double r = std::hypot(p.x, p.y);
    EXPECT_GT(r, shore);
    EXPECT_LT(r - shore, 6.0);
    EXPECT_NEAR(glm::length(e.velocity), 2.0, 1e-12);
    EXPECT_GT(glm::dot(e.velocity, -Vec3(p.x, p.y, 0.0)) / (2.0 * r), 0.9);  // about towards the centre
  }
  EXPECT_GT(valid, 380);
  coast.velocity = Vec3(0, 0, 0.5);
  const Emission fixed = CoastEmitter(coast).emit(ground, 5, 2, 0);
  EXPECT_EQ(fixed.velocity, Vec3(0, 0, 0.5));
}

TEST(Emitter, SurfaceEmissionsAreJustOutsideTheGround) {
  const ImplicitTerrain ground = island();
  SurfaceEmitterParams surface;
  surface.area = AreaXY{{-15, -15}, {15, 15}};
  surface.offset = 0.3;
  surface.normalSpeed = 1.0;
  const SurfaceEmitter emitter(surface);
  for (int i = 0; i < 300; ++i) {
    const Emission e = emitter.emit(ground, 8, 0, i);
    ASSERT_TRUE(isValidEmission(e));
    const double distance = glm::length(e.position - Vec3(0, 0, -5)) - 20.0;
    EXPECT_GT(distance, 0.0);
    EXPECT_LE(distance, 0.3 + 1e-6);
    EXPECT_GT(e.position.z, -5.0);  // the top of the ball, seen from above
    const Vec3 outward = glm::normalize(e.position - Vec3(0, 0, -5));
    EXPECT_NEAR(glm::dot(e.velocity, outward), 1.0, 1e-6);
  }
}

TEST(Emitter, StrokeEmissionsAreUniformInArcLength) {
  const ImplicitTerrain ground = island();
  StrokeEmitterParams stroke;
  stroke.points = {Vec3(-30, 30, 20), Vec3(-20, 30, 20), Vec3(-20, 0, 20)};  // 10 m then 30 m
  stroke.tangentSpeed = 2.0;
  const StrokeEmitter emitter(stroke);
  EXPECT_DOUBLE_EQ(emitter.length(), 40.0);
  int first = 0;
  const int n = 8000;
  for (int i = 0; i < n; ++i) {
    const Emission e = emitter.emit(ground, 6, 0, i);
    const Vec3& p = e.position;
    EXPECT_EQ(p.z, 20.0);
    if (p.y == 30.0 && p.x < -20.0) {
      ++first;
      EXPECT_EQ(e.velocity, Vec3(2, 0, 0));
    } else {
      EXPECT_NEAR(p.x, -20.0, 1e-12);
      EXPECT_NEAR(glm::length(e.velocity - Vec3(0, -2, 0)), 0.0, 1e-12);
    }
  }
  EXPECT_NEAR(double(first) / n, 0.25, 0.02);
  stroke.jitterRadius = 0.5;
  const Emission j = StrokeEmitter(stroke).emit(ground, 6, 0, 1);
  EXPECT_TRUE(isValidEmission(j));
}

TEST(Emitter, BadParametersThrowNamingTheField) {
  RainEmitterParams rain;
  rain.area = {{0, 0}, {0, 1}};
  EXPECT_EQ(errorField([&] { RainEmitter{rain}; }), "area");
  rain = {};
  rain.altitude = std::nan("");
  EXPECT_EQ(errorField([&] { RainEmitter{rain}; }), "altitude");
  rain = {};
  rain.mask = Grid<float>();
  EXPECT_EQ(errorField([&] { RainEmitter{rain}; }), "mask");
  rain.mask = Grid<float>(GridGeometry{2, 2, {0, 0}, {1, 1}}, 0.0f);
  EXPECT_EQ(errorField([&] { RainEmitter{rain}; }), "mask");  // all zero
  rain.mask = Grid<float>(GridGeometry{2, 2, {0, 0}, {1, 1}}, -1.0f);
  EXPECT_EQ(errorField([&] { RainEmitter{rain}; }), "mask");
  rain = {};
  rain.maxTries = 0;
  EXPECT_EQ(errorField([&] { RainEmitter{rain}; }), "max_tries");

  SourceEmitterParams src;
  src.jitterRadius = -1;
  EXPECT_EQ(errorField([&] { SourceEmitter{src}; }), "jitter");
  src = {};
  src.position.y = std::nan("");
  EXPECT_EQ(errorField([&] { SourceEmitter{src}; }), "position");

  CoastEmitterParams coast;
  coast.band = -1;
  EXPECT_EQ(errorField([&] { CoastEmitter{coast}; }), "band");
  coast = {};
  coast.band = std::nan("");
  EXPECT_EQ(errorField([&] { CoastEmitter{coast}; }), "band");
  coast = {};
  coast.depth = 0;
  EXPECT_EQ(errorField([&] { CoastEmitter{coast}; }), "depth");
  coast = {};
  coast.waterLevel = INFINITY;
  EXPECT_EQ(errorField([&] { CoastEmitter{coast}; }), "water_level");
  coast = {};
  coast.probeDirections = 2;
  EXPECT_EQ(errorField([&] { CoastEmitter{coast}; }), "probeDirections");

  SurfaceEmitterParams surface;
  surface.offset = 0;
  EXPECT_EQ(errorField([&] { SurfaceEmitter{surface}; }), "offset");

  StrokeEmitterParams stroke;
  stroke.points = {Vec3(1.0)};
  EXPECT_EQ(errorField([&] { StrokeEmitter{stroke}; }), "points");
  stroke.points = {Vec3(0.0), Vec3(1.0)};
  stroke.jitterRadius = std::nan("");
  EXPECT_EQ(errorField([&] { StrokeEmitter{stroke}; }), "jitter");
}
