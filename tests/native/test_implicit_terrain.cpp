// Implicit terrain (thesis §5.5.3): metaball kernel (eq. 5.13, normalised), spatial hash against
// brute force, sphere tracing against analytic surfaces.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <numbers>
#include <random>

#include "atoll/core/BallVolume.h"
#include "atoll/core/Error.h"
#include "atoll/terrain/ImplicitTerrain.h"

using namespace Atoll;
using namespace Atoll::terrain;

namespace {

constexpr double kPi = std::numbers::pi;

// The kernel as the documentation writes it, independently of the implementation.
double coneKernel(const Vec3& c, double R, double Q, const Vec3& p) {
  const double d = std::sqrt((p.x - c.x) * (p.x - c.x) + (p.y - c.y) * (p.y - c.y) + (p.z - c.z) * (p.z - c.z));
  return d < R ? 3.0 * Q / (kPi * R * R) * (1.0 - d / R) : 0.0;  // moves a plane through c by Q
}

Box3 cube(double half) { return Box3{Vec3(-half), Vec3(half)}; }

ImplicitTerrainOptions withVolumeResolution(int n) {
  ImplicitTerrainOptions o;
  o.volumeResolution = n;
  return o;
}

ImplicitTerrainOptions withMinStep(double step) {
  ImplicitTerrainOptions o;
  o.minStep = step;
  return o;
}

}  // namespace

TEST(ImplicitTerrain, MetaballMovesAPlaneThroughItsCentreByQ) {
  // Simpson on int_0^R 2 pi r dF(r) dr over the disc where the plane cuts the ball: to first
  // order the volume a distance field's zero set moves by.
  const double R = 1.7, Q = -2.3;
  const Metaball ball{Vec3(0.3, -0.2, 1.0), R, Q};
  const int n = 2000;
  const double h = R / n;
  double sum = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double r = i * h;
    const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    sum += w * 2.0 * kPi * r * ImplicitTerrain::metaballKernel(ball, ball.center + Vec3(r, 0, 0));
  }
  EXPECT_NEAR(sum * h / 3.0, Q, 1e-6 * std::abs(Q));
}

TEST(ImplicitTerrain, ReturnsTheChangeOfTheSurfaceItMade) {
  // The volume under the zero set, counted on a fine lattice (120^3 midpoints) before and after
  // one metaball: applyChange returns it, and it is Q on a plane through the centre.
  for (const double Q : {0.3, -0.3}) {
    ImplicitTerrain terrain(Sdf::halfSpaceBelow(0.0), cube(10.0));
    const Vec3 c(0.1, 0.2, 0.0);
    const double R = 2.0;
    auto inside = [&](const ImplicitTerrain& t) {
      const int n = 120;
      const double h = 2.0 * R / n;
      double count = 0.0;
      for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
          for (int i = 0; i < n; ++i) count += t.value(c - Vec3(R) + Vec3(i + 0.5, j + 0.5, k + 0.5) * h) < 0.0;
      return count * h * h * h;
    };
    const double before = inside(terrain);
    const double returned = terrain.applyChange(c, R, Q);
    const double measured = inside(terrain) - before;
    // Q to first order: the kernel is read at the displaced surface, a little off the plane.
    EXPECT_NEAR(measured, Q, 0.06 * std::abs(Q));
    EXPECT_NEAR(returned, measured, 0.03 * std::abs(Q));
  }
}

TEST(ImplicitTerrain, DepositionAddsGroundDetachmentDigs) {
  ImplicitTerrain terrain(Sdf::halfSpaceBelow(0.0), cube(10.0));
  const Vec3 above(0, 0, 0.2), below(3, 0, -0.2);
  EXPECT_FALSE(terrain.inside(above));
  EXPECT_TRUE(terrain.inside(below));
  terrain.applyChange(Vec3(0, 0, 0), 1.0, 2.0);   // deposit: bump
  terrain.applyChange(Vec3(3, 0, 0), 1.0, -2.0);  // detach: hole
  EXPECT_TRUE(terrain.inside(above));
  EXPECT_FALSE(terrain.inside(below));
}

TEST(ImplicitTerrain, MatterVolumeIsBaseEstimatePlusTheChangesMade) {
  ImplicitTerrain terrain(Sdf::sphere(Vec3(0.0), 5.0), cube(8.0));
  const double sphere = 4.0 / 3.0 * kPi * 125.0;
  EXPECT_NEAR(terrain.baseVolume(), sphere, 0.01 * sphere);
  EXPECT_EQ(terrain.matterVolume(), terrain.baseVolume());
  const double a = terrain.applyChange(Vec3(5, 0, 0), 1.0, 0.75);
  const double b = terrain.applyChange(Vec3(0, 5, 0), 0.5, -0.25);
  EXPECT_EQ(terrain.applyChange(Vec3(0, 0, 5), 0.5, 0.0), 0.0);  // nothing added
  EXPECT_EQ(terrain.metaballCount(), 2u);
  EXPECT_GT(a, 0.0);
  EXPECT_LT(b, 0.0);
  EXPECT_NEAR(terrain.matterVolume(), terrain.baseVolume() + a + b, 1e-12);
}

TEST(ImplicitTerrain, SpatialHashEqualsBruteForceWithTenThousandMetaballs) {
  const Box3 bounds{Vec3(0, 0, -10), Vec3(100, 100, 10)};
  ImplicitTerrain terrain(Sdf::halfSpaceBelow(0.0), bounds, withVolumeResolution(16));
  std::mt19937_64 gen(42);
  std::uniform_real_distribution<double> ux(0.0, 100.0), uz(-2.0, 2.0), ur(0.5, 1.0), uq(-1.0, 1.0);
  for (int n = 0; n < 10000; ++n) terrain.applyChange(Vec3(ux(gen), ux(gen), uz(gen)), ur(gen), uq(gen));
  // A larger ball at the end rebuilds the hash with bigger cells: still exact.
  terrain.applyChange(Vec3(50, 50, 0), 3.0, 5.0);
  const std::vector<Metaball> balls = terrain.metaballs();
  ASSERT_EQ(balls.size(), 10001u);

  std::size_t visited = 0;
  const int samples = 4000;
  for (int s = 0; s < samples; ++s) {
    const Vec3 p(ux(gen), ux(gen), uz(gen));
    double brute = p.z;  // the base plane
    for (const Metaball& b : balls) brute -= coneKernel(b.center, b.radius, b.volume, p);
    ASSERT_NEAR(terrain.value(p), brute, 1e-12) << "at sample " << s;
    visited += terrain.metaballsVisited(p);
  }
  // Each evaluation looks at one cell: a tiny fraction of the 10 001 metaballs.
  EXPECT_LT(double(visited) / samples, 0.02 * balls.size());
}

TEST(ImplicitTerrain, SphereTracingHitsAPlaneOnTheSurface) {
  const double h = 2.0;
  ImplicitTerrain terrain(Sdf::halfSpaceBelow(h), cube(20.0));
  std::mt19937_64 gen(1);
  std::uniform_real_distribution<double> u(-15.0, 15.0);
  for (int n = 0; n < 200; ++n) {
    const Vec3 a(u(gen), u(gen), h + 0.01 + std::abs(u(gen)));
    const Vec3 b(u(gen), u(gen), h - 0.01 - std::abs(u(gen)));
    const auto hit = terrain.intersect(a, b);
    ASSERT_TRUE(hit.has_value());
    EXPECT_NEAR(hit->point.z, h, 1e-7);
    EXPECT_LE(hit->point.z, h);  // the inside end of the bracket
    EXPECT_NEAR(hit->normal.z, 1.0, 1e-9);
    const double tExact = (a.z - h) / (a.z - b.z);
    EXPECT_NEAR(hit->t, tExact, 1e-7);
    // A segment staying above misses.
    EXPECT_FALSE(terrain.intersect(a, Vec3(b.x, b.y, h + 0.005)).has_value());
  }
}

TEST(ImplicitTerrain, SphereTracingHitsASphereFirstEntryWithAnalyticNormal) {
  const Vec3 c(1.0, -2.0, 0.5);
  const double R = 5.0;
  ImplicitTerrain terrain(Sdf::sphere(c, R), cube(20.0));
  std::mt19937_64 gen(7);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int n = 0; n < 200; ++n) {
    Vec3 d(g(gen), g(gen), g(gen));
    const Vec3 a = c + glm::normalize(d) * 12.0;
    const Vec3 b = c - glm::normalize(d) * 12.0 + Vec3(g(gen), g(gen), g(gen));  // through the ball
    // Analytic first entry: |a + t (b - a) - c| = R.
    const Vec3 ab = b - a, ac = a - c;
    const double A = glm::dot(ab, ab), B = 2.0 * glm::dot(ab, ac), C = glm::dot(ac, ac) - R * R;
    const double disc = B * B - 4 * A * C;
    const auto hit = terrain.intersect(a, b);
    if (disc <= 0.0) {
      EXPECT_FALSE(hit.has_value());
      continue;
    }
    const double t = (-B - std::sqrt(disc)) / (2 * A);
    ASSERT_TRUE(hit.has_value());
    EXPECT_NEAR(hit->t, t, 1e-7);
    EXPECT_NEAR(glm::length(hit->point - c), R, 1e-6);
    const Vec3 normal = glm::normalize(hit->point - c);
    EXPECT_NEAR(glm::dot(hit->normal, normal), 1.0, 1e-8);
  }
}

TEST(ImplicitTerrain, SphereTracingFindsTheBottomOfAMetaballHole) {
  // Plane z = 0 with a hole of amplitude A = 1 and radius R = 2 at the origin: along the Z axis
  // f~ = z + A (1 + z / R) for -R < z < 0, zero at z = -A / (1 + A / R) = -2/3.
  const double R = 2.0, A = 1.0;
  ImplicitTerrain terrain(Sdf::halfSpaceBelow(0.0), cube(10.0));
  terrain.applyChange(Vec3(0.0), R, -A * kPi * R * R / 3.0);
  const auto hit = terrain.intersect(Vec3(0, 0, 5), Vec3(0, 0, -5));
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->point.z, -A / (1.0 + A / R), 1e-7);
  // Slanted rays into the hole agree with bisection on the brute-force field.
  for (double x : {0.3, 0.7, 1.2}) {
    const Vec3 a(x, 0.2, 3.0), b(x, 0.2, -3.0);
    const auto h2 = terrain.intersect(a, b);
    ASSERT_TRUE(h2.has_value());
    double lo = 3.0, hi = -3.0;  // z bracket: f(lo) > 0 >= f(hi)
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      const Vec3 p(x, 0.2, mid);
      (p.z - coneKernel(Vec3(0.0), R, -A * kPi * R * R / 3.0, p) <= 0.0 ? hi : lo) = mid;
    }
    EXPECT_NEAR(h2->point.z, hi, 1e-7);
  }
}

TEST(ImplicitTerrain, StartingInsideReturnsTheStart) {
  ImplicitTerrain terrain(Sdf::halfSpaceBelow(0.0), cube(10.0));
  const auto hit = terrain.intersect(Vec3(1, 1, -1), Vec3(1, 1, 2));
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->t, 0.0);
  EXPECT_EQ(hit->point, Vec3(1, 1, -1));
}

TEST(ImplicitTerrain, HeightFieldSdfIsTheDistanceToAnInclinedPlane) {
  GridGeometry g{41, 41, {-20.0, -20.0}, {1.0, 1.0}};
  Grid<float> heights(g);
  const double s = 0.25;  // exactly representable slope: h = s x + 1
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) heights(i, j) = static_cast<float>(s * g.position(i, j).x + 1.0);
  const Sdf f = Sdf::heightField(heights);
  const Vec3 n = glm::normalize(Vec3(-s, 0.0, 1.0));
  for (const Vec3& p : {Vec3(0.3, 2.0, 4.0), Vec3(-7.1, 3.3, -2.0), Vec3(11.0, -5.5, 1.0)})
    EXPECT_NEAR(f(p), glm::dot(p - Vec3(0, 0, 1.0), n), 1e-12);

  ImplicitTerrain terrain(f, Box3{Vec3(-20, -20, -10), Vec3(20, 20, 10)});
  const auto hit = terrain.intersect(Vec3(2.0, 1.0, 8.0), Vec3(-3.0, 0.0, -8.0));
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->point.z, s * hit->point.x + 1.0, 1e-7);
  EXPECT_NEAR(glm::dot(hit->normal, n), 1.0, 1e-8);
  EXPECT_DOUBLE_EQ(terrain.contactVolume(0.5), Atoll::sphereVolume(0.5));  // a volume: ground all around a contact
}

TEST(ImplicitTerrain, HeightFieldSdfIsContinuousAndHitsLandOnTheErodedSurface) {
  GridGeometry g{33, 33, {0.0, 0.0}, {2.0, 2.0}};
  Grid<float> heights(g);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) heights(i, j) = static_cast<float>(3.0 * std::sin(0.3 * i) * std::cos(0.2 * j));
  const Sdf f = Sdf::heightField(heights);
  // Across a cell edge (x = 10), 1.5 m above the ground: no jump.
  for (double y : {3.3, 17.1, 40.0}) EXPECT_NEAR(f(Vec3(10.0 - 1e-9, y, 1.5)), f(Vec3(10.0 + 1e-9, y, 1.5)), 1e-8);

  ImplicitTerrain terrain(f, Box3{Vec3(0, 0, -10), Vec3(64, 64, 10)});
  std::mt19937_64 gen(11);
  std::uniform_real_distribution<double> u(2.0, 62.0), q(-1.0, 1.0);
  for (int n = 0; n < 400; ++n) {
    const double x = u(gen), y = u(gen);
    terrain.applyChange(Vec3(x, y, -f(Vec3(x, y, 0.0))), 1.5, q(gen));  // about on the ground
  }
  int hits = 0;
  for (int n = 0; n < 300; ++n) {
    const Vec3 a(u(gen), u(gen), 8.0), b(u(gen), u(gen), -8.0);
    const auto hit = terrain.intersect(a, b);
    if (!hit || hit->t == 0.0) continue;
    ++hits;
    EXPECT_LE(terrain.value(hit->point), 0.0);
    EXPECT_GT(terrain.value(hit->point), -1e-6);
    EXPECT_GT(terrain.value(a + (b - a) * (hit->t - 1e-6)), 0.0);  // nothing inside before it, at least just before
  }
  EXPECT_GT(hits, 250);
}

TEST(ImplicitTerrain, PrimitivesAndCombinations) {
  const Sdf box = Sdf::box(Vec3(-1, -2, -3), Vec3(1, 2, 3));
  EXPECT_NEAR(box(Vec3(0, 0, 0)), -1.0, 1e-15);  // nearest face x = +-1
  EXPECT_NEAR(box(Vec3(3, 0, 0)), 2.0, 1e-15);   // face
  EXPECT_NEAR(box(Vec3(4, 6, 0)), 5.0, 1e-15);   // edge: (3, 4) away
  const Sdf ball = Sdf::sphere(Vec3(0, 0, 3), 1.0);
  const Sdf both = Sdf::unionOf(box, ball);
  EXPECT_NEAR(both(Vec3(0, 0, 3.5)), -0.5, 1e-15);
  const Sdf carved = Sdf::differenceOf(box, ball);
  EXPECT_NEAR(carved(Vec3(0, 0, 2.9)), 0.9, 1e-15);  // inside the ball: outside the ground
  EXPECT_NEAR(Sdf::intersectionOf(box, ball)(Vec3(0, 0, 2.5)), -0.5, 1e-15);
  EXPECT_TRUE(Sdf().empty());
  EXPECT_TRUE(std::isinf(Sdf()(Vec3(0.0))));
  const Sdf custom = Sdf::function([](const Vec3& p) { return p.z - std::sin(p.x); });
  EXPECT_NEAR(custom(Vec3(1.0, 0.0, 2.0)), 2.0 - std::sin(1.0), 1e-15);
}

TEST(ImplicitTerrain, SampleAndDensityMatchValueWhateverTheThreadCount) {
  ImplicitTerrain terrain(Sdf::sphere(Vec3(0.0), 4.0), cube(6.0));
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  for (int n = 0; n < 300; ++n) terrain.applyChange(Vec3(u(gen), u(gen), u(gen)), 0.8, u(gen) * 0.1);
  Grid3Geometry g;
  g.nx = 24;
  g.ny = 20;
  g.nz = 16;
  g.origin = Vec3(-6.0);
  g.voxelSize = 0.5;
  Grid3<float> one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = terrain.sample(g);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = terrain.sample(g);
  }
  ASSERT_EQ(one.values(), two.values());
  for (int k = 0; k < g.nz; k += 3)
    for (int j = 0; j < g.ny; j += 3)
      for (int i = 0; i < g.nx; i += 3) EXPECT_EQ(one(i, j, k), static_cast<float>(terrain.value(g.position(i, j, k))));
  const Grid3<float> density = terrain.sampleDensity(g);
  for (std::size_t n = 0; n < density.size(); ++n) {
    const double expected = std::clamp(0.5 - double(one.values()[n]) / g.voxelSize, 0.0, 1.0);
    EXPECT_NEAR(density.values()[n], expected, 1e-6);
  }
  EXPECT_EQ(ImplicitTerrain::densityFromDistance(-10.0, 1.0), 1.0f);
  EXPECT_EQ(ImplicitTerrain::densityFromDistance(10.0, 1.0), 0.0f);
  EXPECT_EQ(ImplicitTerrain::densityFromDistance(0.0, 1.0), 0.5f);
}

TEST(ImplicitTerrain, BadInputsThrowNamingTheField) {
  auto field = [](auto&& f) {
    try {
      f();
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string("no error");
  };
  EXPECT_EQ(field([] { ImplicitTerrain t(Sdf(), cube(1.0)); }), "implicitTerrain.base");
  EXPECT_EQ(field([] { ImplicitTerrain t(Sdf::halfSpaceBelow(0), Box3{Vec3(0.0), Vec3(1, 0, 1)}); }), "implicitTerrain.bounds");
  EXPECT_EQ(field([] { ImplicitTerrain t(Sdf::halfSpaceBelow(0), cube(1.0), withMinStep(-1.0)); }), "implicitTerrain.minStep");
  EXPECT_EQ(field([] { ImplicitTerrain t(Sdf::halfSpaceBelow(0), cube(1.0), withVolumeResolution(1)); }),
            "implicitTerrain.volumeResolution");
  EXPECT_EQ(field([] { Sdf::sphere(Vec3(0.0), -1.0); }), "sdf.sphere.radius");
  EXPECT_EQ(field([] { Sdf::halfSpaceBelow(std::nan("")); }), "sdf.plane.height");
  EXPECT_EQ(field([] { Sdf::box(Vec3(1.0), Vec3(0.0)); }), "sdf.box");
  EXPECT_EQ(field([] { Sdf::heightField(Grid<float>(GridGeometry{1, 5, {}, {1, 1}})); }), "sdf.heightField.grid");
  ImplicitTerrain t(Sdf::halfSpaceBelow(0), cube(1.0));
  EXPECT_EQ(field([&] { t.applyChange(Vec3(0.0), 0.0, 1.0); }), "implicitTerrain.applyChange.radius");
  EXPECT_EQ(field([&] { t.applyChange(Vec3(0.0), std::nan(""), 1.0); }), "implicitTerrain.applyChange.radius");
  EXPECT_EQ(field([&] { t.applyChange(Vec3(std::nan("")), 1.0, 1.0); }), "implicitTerrain.applyChange.center");
  EXPECT_EQ(field([&] { t.applyChange(Vec3(0.0), 1.0, std::nan("")); }), "implicitTerrain.applyChange.volume");
  EXPECT_EQ(field([&] { t.sample(Grid3Geometry{}); }), "implicitTerrain.sample.geometry");
  EXPECT_EQ(t.metaballCount(), 0u);
}
