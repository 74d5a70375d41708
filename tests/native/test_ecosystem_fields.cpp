// Skeleton fields (distance_T, direction_T, inside_T, Gaussian deposition weights, thesis §3.4.1,
// §3.5.1) and height modifiers (thesis §3.5.2, eq. 3.9), checked against analytic truths.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "atoll/core/Error.h"
#include "atoll/ecosystem/HeightModifiers.h"
#include "atoll/ecosystem/SkeletonFields.h"

using namespace Atoll;
using namespace Atoll::ecosystem;

namespace {

GridGeometry testGrid() {
  GridGeometry g;
  g.nx = 41;
  g.ny = 33;
  g.origin = {-3.5, 2.25};
  g.cellSize = {0.5, 0.75};
  return g;
}

Skeleton point(Vec2 p) { return {SkeletonKind::Point, {p}}; }

Skeleton circle(Vec2 c, double r, int n) {
  Skeleton s{SkeletonKind::Region, {}};
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * std::numbers::pi * k / n;
    s.points.push_back({c.x + r * std::cos(a), c.y + r * std::sin(a)});
  }
  return s;
}

template <class F>
std::string fieldOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.field();
  }
  return "(no error)";
}

/// Reference: the distance and nearest point of every sample by brute force over closestPoint()
/// and contains() of every skeleton.
void bruteForce(const GridGeometry& g, const std::vector<const Skeleton*>& skeletons, Grid<double>& distance,
                Grid<Vec2>& direction) {
  distance = Grid<double>(g);
  direction = Grid<Vec2>(g);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const Vec2 p = g.position(i, j);
      bool in = false;
      for (const Skeleton* s : skeletons) in = in || contains(*s, p);
      if (in) continue;
      double best = INFINITY;
      Vec2 q;
      for (const Skeleton* s : skeletons) {
        const ClosestPoint c = closestPoint(*s, p);
        if (c.distance < best) {
          best = c.distance;
          q = c.point;
        }
      }
      distance(i, j) = best;
      direction(i, j) = best > 0 ? (q - p) * (1.0 / best) : Vec2{};
    }
  }
}

}  // namespace

// ---------------------------------------------------------------- distance, direction, inside

TEST(SkeletonField, PointDistanceAndDirectionAreAnalytic) {
  const GridGeometry g = testGrid();
  const Vec2 c{4.1, 10.3};
  const Skeleton s = point(c);
  const SkeletonField f = skeletonField(g, {&s});
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const Vec2 p = g.position(i, j);
      const double d = std::hypot(c.x - p.x, c.y - p.y);
      ASSERT_NEAR(f.distance(i, j), d, 1e-12);
      EXPECT_NEAR(f.direction(i, j).x, (c.x - p.x) / d, 1e-12);
      EXPECT_NEAR(f.direction(i, j).y, (c.y - p.y) / d, 1e-12);
      EXPECT_EQ(f.inside(i, j), 0.0);
    }
  }
}

TEST(SkeletonField, SegmentDistanceAndDirectionAreAnalytic) {
  const GridGeometry g = testGrid();
  const Vec2 a{-1.2, 4.0}, b{12.7, 20.1};
  const Skeleton s{SkeletonKind::Curve, {a, b}};
  const SkeletonField f = skeletonField(g, {&s});
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  const Vec2 u{(b.x - a.x) / len, (b.y - a.y) / len};
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const Vec2 p = g.position(i, j);
      const double along = (p.x - a.x) * u.x + (p.y - a.y) * u.y;
      Vec2 q;
      if (along <= 0) {
        q = a;
      } else if (along >= len) {
        q = b;
      } else {
        q = {a.x + along * u.x, a.y + along * u.y};
      }
      const double d = std::hypot(q.x - p.x, q.y - p.y);
      ASSERT_NEAR(f.distance(i, j), d, 1e-9) << i << "," << j;
      if (d > 1e-6) {
        EXPECT_NEAR(f.direction(i, j).x, (q.x - p.x) / d, 1e-7);
        EXPECT_NEAR(f.direction(i, j).y, (q.y - p.y) / d, 1e-7);
      }
    }
  }
}

TEST(SkeletonField, CircleRegionInsideAndDistanceMatchTheCircle) {
  const GridGeometry g = testGrid();
  const Vec2 c{6.0, 14.0};
  const double r = 5.0;
  const int n = 128;
  const Skeleton s = circle(c, r, n);
  const double sagitta = r * (1.0 - std::cos(std::numbers::pi / n));  // polygon vs circle gap
  const SkeletonField f = skeletonField(g, {&s});
  int insideCount = 0;
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const Vec2 p = g.position(i, j);
      const double rho = std::hypot(p.x - c.x, p.y - c.y);
      EXPECT_EQ(f.inside(i, j), contains(s, p) ? 1.0 : 0.0);
      if (std::abs(rho - r) > sagitta + 1e-9) {
        EXPECT_EQ(f.inside(i, j), rho < r ? 1.0 : 0.0) << i << "," << j;
      }
      if (f.inside(i, j) == 1.0) {
        ++insideCount;
        EXPECT_EQ(f.distance(i, j), 0.0);
        EXPECT_EQ(f.direction(i, j), Vec2{});
      } else if (rho > r) {
        // The inscribed polygon's outline lies between radius r·cos(π/n) and r.
        EXPECT_GE(f.distance(i, j), rho - r - 1e-9);
        EXPECT_LE(f.distance(i, j), rho - r + sagitta + 1e-9);
        if (rho > r + 1.0) {
          const double toward = (f.direction(i, j).x * (c.x - p.x) + f.direction(i, j).y * (c.y - p.y)) / rho;
          EXPECT_GT(toward, 0.999);
        }
      }
    }
  }
  EXPECT_GT(insideCount, 100);
}

TEST(SkeletonField, AcceleratedFieldEqualsBruteForceOnRandomSkeletons) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> ux(-10.0, 70.0), uy(-5.0, 50.0), step(-6.0, 6.0), radius(1.0, 6.0);
  for (int trial = 0; trial < 6; ++trial) {
    GridGeometry g;
    g.nx = 97 + trial * 7;
    g.ny = 61 + trial * 5;
    g.origin = {-2.0, 1.0};
    g.cellSize = {0.6, 0.7};
    std::vector<Skeleton> owned;
    const int count = trial == 0 ? 1 : 3 + trial * 8;
    for (int k = 0; k < count; ++k) {
      const int kind = k % 3;
      Vec2 start{ux(rng), uy(rng)};
      if (kind == 0) {
        owned.push_back(point(start));
      } else if (kind == 1) {
        Skeleton s{SkeletonKind::Curve, {start}};
        for (int m = 0; m < 6; ++m) s.points.push_back(s.points.back() + Vec2{step(rng) + 0.01, step(rng)});
        owned.push_back(s);
      } else {
        owned.push_back(circle(start, radius(rng), 7 + k % 5));
      }
    }
    std::vector<const Skeleton*> skeletons;
    for (const Skeleton& s : owned) skeletons.push_back(&s);
    const SkeletonField f = skeletonField(g, skeletons);
    Grid<double> distance;
    Grid<Vec2> direction;
    bruteForce(g, skeletons, distance, direction);
    for (int j = 0; j < g.ny; ++j) {
      for (int i = 0; i < g.nx; ++i) {
        ASSERT_NEAR(f.distance(i, j), distance(i, j), 1e-12) << "trial " << trial << " at " << i << "," << j;
        ASSERT_NEAR(f.direction(i, j).x, direction(i, j).x, 1e-9);
        ASSERT_NEAR(f.direction(i, j).y, direction(i, j).y, 1e-9);
        bool in = false;
        for (const Skeleton* s : skeletons) in = in || contains(*s, g.position(i, j));
        ASSERT_EQ(f.inside(i, j), in ? 1.0 : 0.0);
      }
    }
  }
}

// markNear() marks exactly the samples where the field of the skeletons gives distance < reach
// or inside > 0 (the spacing the spawner keeps), one skeleton at a time, at reaches between a
// fraction of a cell and many cells, with skeletons partly off the grid.
TEST(MarkNear, MarksWhereTheFieldIsCloserThanTheReachOrInside) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(-8.0, 62.0), uy(-6.0, 50.0), step(-6.0, 6.0), radius(0.5, 7.0);
  GridGeometry g;
  g.nx = 103;
  g.ny = 71;
  g.origin = {-2.0, 1.0};
  g.cellSize = {0.6, 0.7};
  int marked = 0, checked = 0;
  for (int trial = 0; trial < 24; ++trial) {
    std::vector<Skeleton> owned;
    for (int k = 0; k < 1 + trial % 5; ++k) {
      const Vec2 start{ux(rng), uy(rng)};
      if ((trial + k) % 3 == 0) {
        owned.push_back(point(start));
      } else if ((trial + k) % 3 == 1) {
        Skeleton s{SkeletonKind::Curve, {start}};
        for (int m = 0; m < 5; ++m) s.points.push_back(s.points.back() + Vec2{step(rng) + 0.01, step(rng)});
        owned.push_back(s);
      } else {
        owned.push_back(circle(start, radius(rng), 5 + k % 6));
      }
    }
    std::vector<const Skeleton*> skeletons;
    for (const Skeleton& s : owned) skeletons.push_back(&s);
    const SkeletonField f = skeletonField(g, skeletons);
    // Reaches that fall on sample distances too: a sample at exactly `reach` is not marked.
    const double reach = trial % 4 == 0 ? f.distance(g.nx / 2, g.ny / 2) : 0.2 + 0.7 * (trial % 9);
    if (!(reach > 0.0)) continue;
    std::vector<char> mask(g.count(), 0);
    for (const Skeleton& s : owned) markNear(mask, g, s, reach);
    for (std::size_t k = 0; k < g.count(); ++k) {
      const bool near = f.distance.values()[k] < reach || f.inside.values()[k] > 0.0;
      ASSERT_EQ(mask[k] != 0, near) << "trial " << trial << " sample " << k << " distance " << f.distance.values()[k];
      marked += near, ++checked;
    }
  }
  EXPECT_GT(marked, checked / 50);  // the cases are not all empty
  EXPECT_LT(marked, checked / 2);   // nor all full
}

TEST(MarkNear, BadInputsNameTheField) {
  const GridGeometry g = testGrid();
  std::vector<char> mask(g.count(), 0);
  const Skeleton ok = point({1, 3});
  EXPECT_EQ(fieldOf([&] { markNear(mask, g, ok, 0.0); }), "reach");
  EXPECT_EQ(fieldOf([&] { markNear(mask, g, ok, NAN); }), "reach");
  EXPECT_EQ(fieldOf([&] { markNear(mask, g, Skeleton{SkeletonKind::Curve, {{1, 1}}}, 1.0); }), "skeleton");
  std::vector<char> short_(3, 0);
  EXPECT_EQ(fieldOf([&] { markNear(short_, g, ok, 1.0); }), "mask");
}

TEST(SkeletonField, NoSkeletonGivesTheDocumentedFarDistance) {
  const GridGeometry g = testGrid();
  const SkeletonField f = skeletonField(g, {});
  const double far = noObjectDistance(g);
  EXPECT_TRUE(std::isfinite(far));
  EXPECT_GT(far, 5.0 * std::hypot(g.nx * g.cellSize.x, g.ny * g.cellSize.y));
  for (std::size_t k = 0; k < f.distance.size(); ++k) {
    EXPECT_EQ(f.distance.values()[k], far);
    EXPECT_EQ(f.direction.values()[k], Vec2{});
    EXPECT_EQ(f.inside.values()[k], 0.0);
  }
}

TEST(SkeletonField, SkeletonOutsideTheGridStillMeasuresDistance) {
  const GridGeometry g = testGrid();
  const Skeleton s = point({-100.0, -50.0});
  const SkeletonField f = skeletonField(g, {&s});
  const Vec2 p = g.position(7, 9);
  EXPECT_NEAR(f.distance(7, 9), std::hypot(p.x + 100.0, p.y + 50.0), 1e-12);
}

// ---------------------------------------------------------------- deposition weights

TEST(DepositionWeights, PointKernelIntegratesToTheAmountAndMatchesTheGaussian) {
  GridGeometry g;
  g.nx = g.ny = 121;
  g.origin = {0, 0};
  g.cellSize = {0.5, 0.5};
  const double sigma = 3.0, amount = 2.5;
  const Vec2 c = g.position(60, 60);
  Grid<double> w(g, 0.0);
  EXPECT_EQ(addDepositionWeights(w, point(c), sigma, amount), amount);
  double total = 0.0, peak = 0.0;
  for (double v : w.values()) {
    total += v;
    peak = std::max(peak, v);
  }
  EXPECT_NEAR(total * 0.25, amount, 1e-12);
  EXPECT_EQ(w(60, 60), peak);
  // The continuous normalised Gaussian amount / (2π σ²), up to the 4σ truncation (e^-8).
  EXPECT_NEAR(peak / (amount / (2.0 * std::numbers::pi * sigma * sigma)), 1.0, 1e-3);
  for (int j = 0; j < g.ny; j += 3) {
    for (int i = 0; i < g.nx; i += 3) {
      const Vec2 p = g.position(i, j);
      const double d2 = (p.x - c.x) * (p.x - c.x) + (p.y - c.y) * (p.y - c.y);
      const double expected = d2 <= 16.0 * sigma * sigma ? peak * std::exp(-d2 / (2 * sigma * sigma)) : 0.0;
      EXPECT_NEAR(w(i, j), expected, 1e-12 * peak);
    }
  }
}

TEST(DepositionWeights, CurveAndRegionPeakOnTheSkeletonAndAdd) {
  GridGeometry g;
  g.nx = 100;
  g.ny = 80;
  g.cellSize = {1.0, 1.0};
  Grid<double> w(g, 1.0);  // weights add to what is there
  const Skeleton curve{SkeletonKind::Curve, {{20.0, 40.0}, {50.0, 40.0}, {70.0, 40.0}}};
  addDepositionWeights(w, curve, 2.0, 3.0);
  double total = 0.0;
  for (double v : w.values()) total += v - 1.0;
  EXPECT_NEAR(total, 3.0, 1e-12);
  const double onCurve = w(35, 40);
  EXPECT_NEAR(w(20, 40), w(21, 40) * std::exp(0.0), 1e-12);
  for (int i = 20; i <= 70; ++i) EXPECT_NEAR(w(i, 40), onCurve, 1e-12);
  for (double v : w.values()) EXPECT_LE(v, onCurve + 1e-15);
  EXPECT_NEAR((w(35, 42) - 1.0) / (onCurve - 1.0), std::exp(-4.0 / 8.0), 1e-12);

  Grid<double> r(g, 0.0);
  const Skeleton square{SkeletonKind::Region, {{10.5, 10.5}, {30.5, 10.5}, {30.5, 30.5}, {10.5, 30.5}}};
  addDepositionWeights(r, square, 1.5, -4.0);  // absorbs
  total = 0.0;
  for (double v : r.values()) total += v;
  EXPECT_NEAR(total, -4.0, 1e-12);
  for (int j = 11; j <= 30; ++j) {
    for (int i = 11; i <= 30; ++i) EXPECT_NEAR(r(i, j), r(20, 20), 1e-15);
  }
  for (double v : r.values()) EXPECT_GE(v, r(20, 20) - 1e-15);  // most negative inside
  EXPECT_NEAR(r(32, 20) / r(20, 20), std::exp(-1.5 * 1.5 / (2 * 1.5 * 1.5)), 1e-12);
}

TEST(DepositionWeights, EdgeTinySigmaAndOffGrid) {
  GridGeometry g;
  g.nx = g.ny = 50;
  g.cellSize = {2.0, 2.0};
  Grid<double> w(g, 0.0);
  addDepositionWeights(w, point({1.0, 1.0}), 5.0, 1.0);  // half the kernel off the grid
  double total = 0.0;
  for (double v : w.values()) total += v;
  EXPECT_NEAR(total * 4.0, 1.0, 1e-12);

  Grid<double> tiny(g, 0.0);
  addDepositionWeights(tiny, point({20.3, 30.1}), 1e-4, 1.0);  // far below the cell size
  EXPECT_NEAR(tiny(10, 15) * 4.0, 1.0, 1e-12);

  Grid<double> off(g, 0.0);
  EXPECT_EQ(addDepositionWeights(off, point({-500.0, 40.0}), 3.0, 1.0), 0.0);
  for (double v : off.values()) EXPECT_EQ(v, 0.0);
}

// ---------------------------------------------------------------- height modifiers

namespace {

GridGeometry heightGrid() {
  GridGeometry g;
  g.nx = 61;
  g.ny = 51;
  g.origin = {-30.0, -25.0};
  g.cellSize = {1.0, 1.0};
  return g;
}

double coneTruth(Vec2 c, double r, Vec2 p) { return std::max(0.0, 1.0 - std::hypot(p.x - c.x, p.y - c.y) / r); }

}  // namespace

TEST(HeightModifiers, ConeProfileIsExactAtSamples) {
  const GridGeometry g = heightGrid();
  const Vec2 c{2.3, -1.7};
  const Skeleton s = point(c);
  const CoarseHeight cone{CoarseShape::Cone, HeightCategory::Ground, 12.0, 9.5};
  const Grid<float> base(g, 0.0f);
  const Grid<float> h = modifiedHeights(base, 0.0, {{&s, cone}});
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const Vec2 p = g.position(i, j);
      const double truth = 12.0 * coneTruth(c, 9.5, p);
      EXPECT_NEAR(h(i, j), truth, 1e-5);
      bool covers = false;
      EXPECT_NEAR(coarseHeight(cone, s, p, 0.0, 0.0, &covers), truth, 1e-12);
      EXPECT_EQ(covers, truth > 0.0);
    }
  }
}

TEST(HeightModifiers, DomeCylinderPlateauProfiles) {
  EXPECT_DOUBLE_EQ(shapeProfile(CoarseShape::Dome, 3.0, 5.0), 0.8);
  EXPECT_DOUBLE_EQ(shapeProfile(CoarseShape::Cylinder, 4.0, 5.0), 0.6);
  EXPECT_DOUBLE_EQ(shapeProfile(CoarseShape::Plateau, 0.0, 5.0), 1.0);
  EXPECT_DOUBLE_EQ(shapeProfile(CoarseShape::Plateau, 2.5, 5.0), 0.5);
  EXPECT_DOUBLE_EQ(shapeProfile(CoarseShape::Plateau, 5.0, 5.0), 0.0);
  EXPECT_DOUBLE_EQ(shapeProfile(CoarseShape::None, 0.0, 5.0), 0.0);
  EXPECT_DOUBLE_EQ(shapeProfile(CoarseShape::Cone, 7.0, 5.0), 0.0);

  // A reef as a curved cylinder: F bump of 2 m and half-width 3 m along a bent curve.
  const GridGeometry g = heightGrid();
  const Skeleton reef{SkeletonKind::Curve, {{-20.0, 0.5}, {0.5, 0.5}, {10.5, 10.5}}};
  const Grid<float> base(g, -7.0f);
  const Grid<float> h = modifiedHeights(base, 0.0, {{&reef, {CoarseShape::Cylinder, HeightCategory::Surface, 2.0, 3.0}}});
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const double d = closestPoint(reef, g.position(i, j)).distance;
      EXPECT_NEAR(h(i, j), -7.0 + 2.0 * std::sqrt(std::max(0.0, 1.0 - d * d / 9.0)), 1e-5);
    }
  }

  // A sand flat as a plateau: 1.5 m above the ground inside, down to the ground 4 m outside.
  const Skeleton flat{SkeletonKind::Region, {{-10.5, -10.5}, {5.5, -10.5}, {5.5, 5.5}, {-10.5, 5.5}}};
  const Grid<float> p = modifiedHeights(base, 0.0, {{&flat, {CoarseShape::Plateau, HeightCategory::Surface, 1.5, 4.0}}});
  EXPECT_NEAR(p(g.nx / 2, g.ny / 2), -5.5, 1e-6);  // (0, 0) inside
  const double t = 1.5 / 4.0;                      // x = 7: 1.5 m beyond the outline at x = 5.5
  EXPECT_NEAR(p(30 + 7, 25), -7.0 + 1.5 * (1.0 - t * t * (3.0 - 2.0 * t)), 1e-6);
  EXPECT_NEAR(p(30 + 10, 25), -7.0, 1e-6);  // x = 10: beyond the margin
}

TEST(HeightModifiers, Equation39OnHandBuiltCases) {
  const GridGeometry g = heightGrid();
  Grid<float> base(g);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) base(i, j) = static_cast<float>(-20.0 + 0.1 * i - 0.05 * j);
  }
  const double L = 1.0;
  const Vec2 c1{-5.0, 0.0}, c2{4.0, 2.0}, c3{0.0, -3.0};
  const Skeleton s1 = point(c1), s2 = point(c2), s3 = point(c3);
  const double r1 = 10.0, r2 = 8.0, r3 = 12.0;
  auto groundTop = [&](double a, double f, double h0) { return h0 + f * (a - h0); };
  auto altitudeTop = [&](double a, double f, double h0) { return h0 + f * (L - a - h0); };

  // Two G cones overlapping: max. Two A domes: min. Two F cones: sum.
  for (const auto& [k, name] : {std::pair{HeightCategory::Ground, "G"}, std::pair{HeightCategory::Altitude, "A"},
                                std::pair{HeightCategory::Surface, "F"}}) {
    const CoarseHeight o1{CoarseShape::Cone, k, 6.0, r1}, o2{CoarseShape::Cone, k, -3.0, r2};
    const Grid<float> h = modifiedHeights(base, L, {{&s1, o1}, {&s2, o2}});
    for (int j = 0; j < g.ny; ++j) {
      for (int i = 0; i < g.nx; ++i) {
        const Vec2 p = g.position(i, j);
        const double h0 = base(i, j), f1 = coneTruth(c1, r1, p), f2 = coneTruth(c2, r2, p);
        double expected = h0;
        if (k == HeightCategory::Surface) {
          expected = h0 + 6.0 * f1 - 3.0 * f2;
        } else {
          const HeightCategory category = k;  // a structured binding cannot be captured before C++20 in clang 14
          auto top = [&](double a, double f) {
            return category == HeightCategory::Ground ? groundTop(a, f, h0) : altitudeTop(a, f, h0);
          };
          const bool in1 = f1 > 0, in2 = f2 > 0;
          if (in1 && in2) {
            expected =
                k == HeightCategory::Ground ? std::max(top(6.0, f1), top(-3.0, f2)) : std::min(top(6.0, f1), top(-3.0, f2));
          } else if (in1) {
            expected = top(6.0, f1);
          } else if (in2) {
            expected = top(-3.0, f2);
          }
        }
        ASSERT_NEAR(h(i, j), expected, 2e-5) << name << " at " << i << "," << j;
      }
    }
  }

  // G, A and F together: max(H_G, H_A) + H_F; a point covered by no G or A keeps H0 (+ F).
  const CoarseHeight g1{CoarseShape::Cone, HeightCategory::Ground, 6.0, r1};
  const CoarseHeight a2{CoarseShape::Dome, HeightCategory::Altitude, 4.0, r2};
  const CoarseHeight f3{CoarseShape::Dome, HeightCategory::Surface, 1.5, r3};
  const Grid<float> h = modifiedHeights(base, L, {{&s1, g1}, {&s2, a2}, {&s3, f3}});
  int both = 0, none = 0;
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const Vec2 p = g.position(i, j);
      const double h0 = base(i, j), f1 = coneTruth(c1, r1, p);
      const double d2 = std::hypot(p.x - c2.x, p.y - c2.y), d3 = std::hypot(p.x - c3.x, p.y - c3.y);
      const double fa = d2 < r2 ? std::sqrt(1 - d2 * d2 / (r2 * r2)) : 0.0;
      const double ff = d3 < r3 ? std::sqrt(1 - d3 * d3 / (r3 * r3)) : 0.0;
      double ga = h0;
      if (f1 > 0 && fa > 0) {
        ga = std::max(groundTop(6.0, f1, h0), altitudeTop(4.0, fa, h0));
        ++both;
      } else if (f1 > 0) {
        ga = groundTop(6.0, f1, h0);
      } else if (fa > 0) {
        ga = altitudeTop(4.0, fa, h0);
      } else {
        ++none;
      }
      ASSERT_NEAR(h(i, j), ga + 1.5 * ff, 2e-5) << i << "," << j;
    }
  }
  EXPECT_GT(both, 20);
  EXPECT_GT(none, 1000);

  // With no object the heights are the base heights exactly; a None shape changes nothing.
  const Grid<float> same = modifiedHeights(base, L, {{&s1, {CoarseShape::None, HeightCategory::Ground, 100.0, 0.0}}});
  EXPECT_EQ(same.values(), base.values());
}

TEST(HeightModifiers, AltitudeObjectReachesItsDepthBelowTheWater) {
  const GridGeometry g = heightGrid();
  const Grid<float> base(g, -30.0f);
  const Skeleton lagoon{SkeletonKind::Region, {{-10.5, -10.5}, {10.5, -10.5}, {10.5, 10.5}, {-10.5, 10.5}}};
  const Skeleton reef = point({0.0, 0.0});
  // A reef flat 1 m below a water level of 2 m, with a lagoon 8 m deep dug inside: min wins.
  const Grid<float> h = modifiedHeights(base, 2.0,
                                        {{&lagoon, {CoarseShape::Plateau, HeightCategory::Altitude, 1.0, 5.0}},
                                         {&reef, {CoarseShape::Plateau, HeightCategory::Altitude, 8.0, 3.0}}});
  EXPECT_NEAR(h(30, 25), 2.0 - 8.0, 1e-6);      // (0, 0): the lagoon's floor
  EXPECT_NEAR(h(30 + 6, 25), 2.0 - 1.0, 1e-6);  // inside the flat, beyond the lagoon
  EXPECT_NEAR(h(0, 0), -30.0, 1e-6);            // uncovered
}

// ---------------------------------------------------------------- determinism, errors

TEST(SkeletonFieldsDeterminism, SameResultsForOneAndTwoThreads) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 200.0), step(-8.0, 8.0);
  GridGeometry g;
  g.nx = g.ny = 128;
  g.cellSize = {1.5, 1.5};
  std::vector<Skeleton> owned;
  for (int k = 0; k < 60; ++k) {
    Skeleton s{k % 2 ? SkeletonKind::Curve : SkeletonKind::Point, {{u(rng), u(rng)}}};
    if (k % 2) {
      for (int m = 0; m < 4; ++m) s.points.push_back(s.points.back() + Vec2{step(rng) + 0.01, step(rng)});
    }
    owned.push_back(s);
  }
  owned.push_back(circle({100, 100}, 20, 33));
  std::vector<const Skeleton*> ptrs;
  std::vector<std::pair<const Skeleton*, CoarseHeight>> objects;
  for (std::size_t k = 0; k < owned.size(); ++k) {
    ptrs.push_back(&owned[k]);
    objects.push_back({&owned[k], {CoarseShape::Dome, static_cast<HeightCategory>(k % 3), 3.0 + k % 5, 6.0}});
  }
  auto run = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    SkeletonField f = skeletonField(g, ptrs);
    Grid<double> w(g, 0.0);
    for (const Skeleton& s : owned) addDepositionWeights(w, s, 4.0, 1.0);
    Grid<float> h = modifiedHeights(Grid<float>(g, -5.0f), 0.0, objects);
    return std::tuple{f.distance.values(), f.direction.values(), f.inside.values(), w.values(), h.values()};
  };
  EXPECT_TRUE(run(1) == run(2));
}

TEST(SkeletonFieldsErrors, NameTheOffendingField) {
  GridGeometry g = testGrid();
  const Skeleton ok = point({1, 1});
  const Skeleton bad{SkeletonKind::Curve, {{1, 1}}};
  EXPECT_EQ(fieldOf([&] { skeletonField(g, {&ok, &bad}); }), "skeletons[1]");
  EXPECT_EQ(fieldOf([&] { skeletonField(g, {nullptr}); }), "skeletons[0]");
  GridGeometry empty = g;
  empty.nx = 0;
  EXPECT_EQ(fieldOf([&] { skeletonField(empty, {}); }), "grid.nx");
  empty = g;
  empty.ny = -1;
  EXPECT_EQ(fieldOf([&] { skeletonField(empty, {}); }), "grid.ny");
  GridGeometry flat = g;
  flat.cellSize = {0.0, 1.0};
  EXPECT_EQ(fieldOf([&] { skeletonField(flat, {}); }), "grid.cellSize");
  flat.cellSize = {1.0, NAN};
  EXPECT_EQ(fieldOf([&] { skeletonField(flat, {}); }), "grid.cellSize");

  Grid<double> w(g, 0.0);
  EXPECT_EQ(fieldOf([&] { addDepositionWeights(w, ok, 0.0, 1.0); }), "sigma");
  EXPECT_EQ(fieldOf([&] { addDepositionWeights(w, ok, INFINITY, 1.0); }), "sigma");
  EXPECT_EQ(fieldOf([&] { addDepositionWeights(w, ok, 1.0, NAN); }), "amount");
  EXPECT_EQ(fieldOf([&] { addDepositionWeights(w, bad, 1.0, 1.0); }), "skeleton");

  const CoarseHeight cone{CoarseShape::Cone, HeightCategory::Ground, 5.0, 2.0};
  EXPECT_EQ(fieldOf([&] { coarseHeight({CoarseShape::Cone, HeightCategory::Ground, 5.0, -1.0}, ok, {}, 0, 0); }), "radius");
  EXPECT_EQ(fieldOf([&] { coarseHeight({CoarseShape::Cone, HeightCategory::Ground, NAN, 1.0}, ok, {}, 0, 0); }), "amplitude");
  EXPECT_EQ(fieldOf([&] { coarseHeight(cone, ok, {}, NAN, 0); }), "waterLevel");
  EXPECT_EQ(fieldOf([&] { coarseHeight(cone, ok, {}, 0, INFINITY); }), "baseHeight");
  Grid<float> base(g, 0.0f);
  EXPECT_EQ(fieldOf([&] {
              modifiedHeights(base, 0, {{&ok, cone}, {&ok, {CoarseShape::Dome, HeightCategory::Surface, 1.0, 0.0}}});
            }),
            "objects[1].radius");
  EXPECT_EQ(fieldOf([&] {
              modifiedHeights(base, 0, {{&ok, {CoarseShape::Dome, HeightCategory::Surface, INFINITY, 1.0}}});
            }),
            "objects[0].amplitude");
  EXPECT_EQ(fieldOf([&] { modifiedHeights(base, 0, {{&bad, cone}}); }), "objects[0].skeleton");
  EXPECT_EQ(fieldOf([&] { modifiedHeights(base, INFINITY, {}); }), "waterLevel");
  base(2, 3) = NAN;
  EXPECT_EQ(fieldOf([&] { modifiedHeights(base, 0, {}); }), "baseHeights(2, 3)");
  EXPECT_EQ(fieldOf([&] { modifiedHeights(Grid<float>(), 0, {}); }), "baseHeights.nx");
}
