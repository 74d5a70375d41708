// The ecosystem loop (thesis §3.3.1) on a cone island, against what its definitions imply in
// closed form: corals appear on the ring of the depth they like, keep apart, die when the water
// level drops (Fig. 3.5) and reappear lower; deposited material reaches the steady state that
// decay sets; heights follow eq. 3.9; runs are the same for any thread count; a cancelled
// iteration changes nothing.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>

#include "EcosystemCone.h"
#include "atoll/core/Error.h"
#include "atoll/core/Progress.h"
#include "atoll/ecosystem/Ecosystem.h"

namespace {

using namespace Atoll;
using namespace Atoll::ecosystem;
using namespace ecosystem_test;

Definitions corals(double sandRate = 0.0) {
  Definitions d;
  d.materials.push_back(MaterialDefinition{"sand", "", 20.0, 0.05, 0.0, 0.0, 1.0});
  ObjectTypeDefinition coral;
  coral.name = "coral";
  coral.skeleton = SkeletonKind::Point;
  coral.fitness = "gauss(depth, 10, 3)";
  coral.survivalThreshold = 0.5;
  coral.targetSize = 15.0;
  coral.exchangeRadius = 15.0;
  if (sandRate > 0.0) coral.deposition.push_back({"sand", sandRate});
  d.types.push_back(coral);
  return d;
}

EcosystemSettings quiet(int spawns = 1) {
  EcosystemSettings s;
  s.spawnsPerType = spawns;
  s.simulateCurrents = false;
  return s;
}

double radiusOf(const EnvironmentalObject& o) { return Atoll::length(o.skeleton.points.front() - kCentre); }

TEST(EcosystemLoop, ACoralAppearsOnTheRingOfTheDepthItLikes) {
  Ecosystem eco(compileDefinitions(corals()), cone(), 20.0, quiet());
  const IterationReport r = eco.iterate();
  ASSERT_EQ(r.spawned, 1);
  ASSERT_EQ(eco.objects().size(), 1u);
  // Depth 10 m under L = 20 m: H = 10 m, r = (60 - 10) / 0.25 = 200 m.
  EXPECT_NEAR(radiusOf(eco.objects()[0]), ringRadius(20.0, 10.0), 0.5 * kCell);
  EXPECT_GT(eco.objects()[0].fitness, 0.95);
}

TEST(EcosystemLoop, CoralsOfOneTypeKeepApartAndStayOnTheirRing) {
  Ecosystem eco(compileDefinitions(corals()), cone(), 20.0, quiet(4));
  for (int k = 0; k < 3; ++k) eco.iterate();
  const auto& objects = eco.objects();
  ASSERT_EQ(objects.size(), 12u);
  for (std::size_t a = 0; a < objects.size(); ++a) {
    EXPECT_NEAR(radiusOf(objects[a]), ringRadius(20.0, 10.0), kCell);
    for (std::size_t b = a + 1; b < objects.size(); ++b) {
      EXPECT_GE(Atoll::length(objects[a].skeleton.points[0] - objects[b].skeleton.points[0]), 2 * 15.0 - kCell);
    }
  }
}

TEST(EcosystemLoop, LoweringTheWaterLevelKillsShallowCoralsAndNewOnesAppearLower) {
  Ecosystem eco(compileDefinitions(corals()), cone(), 20.0, quiet(3));
  for (int k = 0; k < 2; ++k) eco.iterate();
  const std::size_t before = eco.objects().size();
  ASSERT_GE(before, 6u);
  eco.setWaterLevel(12.0);  // -8 m: the corals at 10 m are now at 2 m (fitness exp(-32/18) = 0.17)
  const IterationReport r = eco.iterate();
  EXPECT_EQ(r.died, static_cast<int>(before));
  EXPECT_EQ(r.spawned, 3);
  for (const EnvironmentalObject& o : eco.objects()) {
    EXPECT_NEAR(radiusOf(o), ringRadius(12.0, 10.0), kCell);  // 232 m: lower on the cone
  }
}

TEST(EcosystemLoop, AForcedObjectStaysWhereTheArtistPutItWhateverItsFitness) {
  Ecosystem eco(compileDefinitions(corals()), cone(), 20.0, quiet(0));
  const std::uint64_t id = eco.addObject(0, Skeleton{SkeletonKind::Point, {{400.0, 400.0}}});  // on the summit, dry
  eco.iterate();
  ASSERT_EQ(eco.objects().size(), 1u);
  EXPECT_EQ(eco.objects()[0].id, id);
  EXPECT_EQ(eco.objects()[0].skeleton.points[0], (Vec2{400.0, 400.0}));
  EXPECT_LT(eco.objects()[0].fitness, 0.01);
  EXPECT_TRUE(eco.removeObject(id));
  EXPECT_FALSE(eco.removeObject(id));
}

TEST(EcosystemLoop, DepositedSandReachesTheSteadyStateThatDecaySets) {
  // With decay k the steady amount is what is deposited per second over k: k ∫M = Σ rates.
  const double rate = 3.0;
  EcosystemSettings s = quiet(2);
  s.transport.tolerance = 1e-6;
  Ecosystem eco(compileDefinitions(corals(rate)), cone(), 20.0, s);
  eco.iterate();
  ASSERT_EQ(eco.objects().size(), 2u);
  eco.iterate();  // now the objects are there when the sand is computed
  const Grid<double>& sand = eco.environment().materials[0];
  double total = 0.0;
  for (double v : sand.values()) total += v;
  total *= kCell * kCell;
  const double deposited = rate * static_cast<double>(eco.objects().size());
  EXPECT_NEAR(0.05 * total, deposited, 0.01 * deposited);
  // Most sand lies near the corals.
  const Vec2 at = eco.objects()[0].skeleton.points[0];
  const int i = static_cast<int>(std::lround(at.x / kCell)), j = static_cast<int>(std::lround(at.y / kCell));
  EXPECT_GT(sand(i, j), 10.0 * sand(0, 0));
}

TEST(EcosystemLoop, ObjectsShapeTheTerrainByEquation39) {
  Definitions d = corals();
  d.types[0].heightFunction = CoarseHeight{CoarseShape::Dome, HeightCategory::Surface, 4.0, 12.0};
  Ecosystem eco(compileDefinitions(d), cone(), 20.0, quiet());
  eco.iterate();
  ASSERT_EQ(eco.objects().size(), 1u);
  const Vec2 at = eco.objects()[0].skeleton.points[0];
  const Environment& env = eco.environment();
  double rise = -1e9;
  for (int j = 0; j < kSide; ++j) {
    for (int i = 0; i < kSide; ++i) {
      const double d2 = Atoll::length(env.heights.geometry().position(i, j) - at);
      const double expected = d2 < 12.0 ? 4.0 * std::sqrt(1.0 - (d2 / 12.0) * (d2 / 12.0)) : 0.0;
      EXPECT_NEAR(env.heights(i, j) - env.baseHeights(i, j), expected, 1e-4);
      rise = std::max(rise, double(env.heights(i, j) - env.baseHeights(i, j)));
    }
  }
  EXPECT_GT(rise, 2.0);
}

TEST(EcosystemLoop, TheSameForAnyThreadCount) {
  auto run = [](int threads) {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    EcosystemSettings s = quiet(3);
    s.simulateCurrents = true;
    Definitions d = corals(2.0);
    d.types[0].currents = CurrentModifier{CurrentEffect::Scale, 20.0, 0.2};
    Ecosystem eco(compileDefinitions(d), cone(), 20.0, s);
    for (int k = 0; k < 3; ++k) eco.iterate();
    return std::make_pair(eco.objects(), eco.environment().materials[0].values());
  };
  const auto one = run(1), two = run(2);
  ASSERT_EQ(one.first.size(), two.first.size());
  for (std::size_t k = 0; k < one.first.size(); ++k) EXPECT_EQ(one.first[k].skeleton.points, two.first[k].skeleton.points);
  EXPECT_EQ(one.second, two.second);
}

TEST(EcosystemLoop, ACancelledIterationChangesNothing) {
  Ecosystem eco(compileDefinitions(corals(1.0)), cone(), 20.0, quiet(2));
  eco.iterate();
  const auto objects = eco.objects();
  const auto sand = eco.environment().materials[0].values();
  JobControl job;
  job.cancel();
  EXPECT_THROW(eco.iterate(&job), Cancelled);
  ASSERT_EQ(eco.objects().size(), objects.size());
  for (std::size_t k = 0; k < objects.size(); ++k) EXPECT_EQ(eco.objects()[k].skeleton.points, objects[k].skeleton.points);
  EXPECT_EQ(eco.environment().materials[0].values(), sand);
}

TEST(EcosystemLoop, BadInputsNameTheirField) {
  const CompiledDefinitions defs = compileDefinitions(corals());
  auto fieldOf = [](auto&& f) {
    try {
      f();
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string("(no error)");
  };
  EcosystemSettings s = quiet();
  s.mask = Grid<double>(GridGeometry{3, 3, {0, 0}, {1, 1}}, 1.0);
  EXPECT_EQ(fieldOf([&] { Ecosystem(defs, cone(), 20.0, s); }), "mask");
  EXPECT_EQ(fieldOf([&] { Ecosystem(defs, cone(), NAN, quiet()); }), "water_level");
  Grid<float> holes = cone();
  holes(3, 3) = NAN;
  EXPECT_EQ(fieldOf([&] { Ecosystem(defs, holes, 20.0, quiet()); }), "heights");
  Ecosystem eco(defs, cone(), 20.0, quiet());
  EXPECT_EQ(fieldOf([&] { eco.addObject(0, Skeleton{SkeletonKind::Curve, {{0, 0}, {1, 1}}}); }), "skeleton");
  EXPECT_EQ(fieldOf([&] { eco.addObject(5, Skeleton{SkeletonKind::Point, {{0, 0}}}); }), "type");
}

}  // namespace

namespace {

using namespace Atoll;
using namespace Atoll::ecosystem;
using namespace ecosystem_test;

TEST(EcosystemLoop, ACurveSeededAtTheBorderOrLongerThanTheGridStillGrows) {
  // Γ = depth climbs to the cone's foot, at the grid's border; a 2 km reef is longer than the
  // 800 m grid. Neither may stop the iteration.
  for (double length : {120.0, 2000.0}) {
    Definitions d;
    ObjectTypeDefinition reef;
    reef.name = "reef";
    reef.skeleton = SkeletonKind::Curve;
    reef.fitness = "1";
    reef.fitting = "depth";
    reef.targetSize = length;
    d.types.push_back(reef);
    EcosystemSettings s;
    s.simulateCurrents = false;
    Ecosystem eco(compileDefinitions(d), cone(), 20.0, s);
    EXPECT_NO_THROW(eco.iterate()) << length;
    EXPECT_NO_THROW(eco.iterate()) << length;
    ASSERT_FALSE(eco.objects().empty()) << length;
    for (const EnvironmentalObject& o : eco.objects()) EXPECT_TRUE(isWellFormed(o.skeleton));
  }
}

TEST(EcosystemLoop, ObjectsRefittedSideBySideDoNotStackOnOneMaximum) {
  // One maximum of Γ at the centre; two rocks placed on either side both climb towards it: the
  // second to arrive goes back to where it was instead of landing on the first.
  Definitions d;
  ObjectTypeDefinition rock;
  rock.name = "rock";
  rock.fitness = "1";
  rock.fitting = "-length(p - vec(400, 400, p.z))";
  rock.targetSize = 10.0;
  d.types.push_back(rock);
  EcosystemSettings s;
  s.simulateCurrents = false;
  s.spawnsPerType = 0;
  Ecosystem eco(compileDefinitions(d), cone(), 20.0, s);
  eco.addObject(0, Skeleton{SkeletonKind::Point, {{370.0, 400.0}}}, false);
  eco.addObject(0, Skeleton{SkeletonKind::Point, {{430.0, 400.0}}}, false);
  eco.iterate();
  ASSERT_EQ(eco.objects().size(), 2u);
  const double gap = Atoll::length(eco.objects()[0].skeleton.points[0] - eco.objects()[1].skeleton.points[0]);
  EXPECT_GE(gap, 2 * 10.0);
  EXPECT_LT(Atoll::length(eco.objects()[0].skeleton.points[0] - kCentre), 1.0);  // the first reached the top
}

// An iteration starts from the skeleton fields the last one ended with, and computes only the
// fields an expression reads; editing an object (here: reshaping it into the same skeleton)
// makes the next iteration compute them all afresh. Both ways give the same objects and
// materials, to the bit, with types that read their own, another point type's, a curve's and
// a region's fields.
TEST(EcosystemLoop, FieldsCarriedOverGiveWhatFieldsComputedAfreshGive) {
  Definitions d = corals(2.0);
  d.types[0].fitness = "gauss(depth, 10, 3) * smoothstep(0, 60, distance_coral) * (1 - 0.5 * inside_lagoon)";
  ObjectTypeDefinition rock;
  rock.name = "rock";
  rock.fitness = "gauss(depth, 4, 3) * (0.5 + 0.5 * smoothstep(0, 80, distance_reef))";
  rock.targetSize = 10.0;
  rock.deposition.push_back({"sand", 1.0});
  ObjectTypeDefinition reef;
  reef.name = "reef";
  reef.skeleton = SkeletonKind::Curve;
  reef.fitness = "gauss(depth, 6, 4)";
  reef.fitting = "gauss(depth, 6, 4) - 0.002 * distance_rock";
  reef.targetSize = 150.0;
  ObjectTypeDefinition lagoon;
  lagoon.name = "lagoon";
  lagoon.skeleton = SkeletonKind::Region;
  lagoon.fitness = "gauss(depth, 14, 4)";
  lagoon.targetSize = 4000.0;
  for (const ObjectTypeDefinition& t : {rock, reef, lagoon}) d.types.push_back(t);
  const CompiledDefinitions defs = compileDefinitions(d);
  Ecosystem carried(defs, cone(), 20.0, quiet(2)), afresh(defs, cone(), 20.0, quiet(2));
  for (int k = 0; k < 5; ++k) {
    carried.iterate();
    if (!afresh.objects().empty()) {
      const EnvironmentalObject& first = afresh.objects().front();
      ASSERT_TRUE(afresh.reshapeObject(first.id, first.skeleton));
    }
    afresh.iterate();
    ASSERT_EQ(carried.objects().size(), afresh.objects().size()) << "iteration " << k;
    for (std::size_t o = 0; o < carried.objects().size(); ++o) {
      EXPECT_EQ(carried.objects()[o].type, afresh.objects()[o].type);
      EXPECT_EQ(carried.objects()[o].skeleton.points, afresh.objects()[o].skeleton.points) << "iteration " << k;
      EXPECT_EQ(carried.objects()[o].fitness, afresh.objects()[o].fitness);
    }
    EXPECT_EQ(carried.environment().materials[0].values(), afresh.environment().materials[0].values());
  }
  std::vector<int> perType(4, 0);
  for (const EnvironmentalObject& o : carried.objects()) ++perType[static_cast<std::size_t>(o.type)];
  for (int t = 0; t < 4; ++t) EXPECT_GT(perType[static_cast<std::size_t>(t)], 0) << "type " << t << " never grew";
}

}  // namespace
