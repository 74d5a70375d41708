// What the ecosystem and erosion give each other (ecosystem/ErosionCoupling.h), in closed form:
// the ground's hardness from the materials' cover, the sediment's supply, a steady ground source
// reaching the steady state its decay sets, a height field's hardness grid sampled bilinearly,
// and the loop's entry points a coupled scene uses (a new terrain, objects carried over with
// their age, a start time).
#include <gtest/gtest.h>

#include <cmath>

#include "EcosystemCone.h"
#include "atoll/core/Error.h"
#include "atoll/ecosystem/Ecosystem.h"
#include "atoll/ecosystem/ErosionCoupling.h"
#include "atoll/terrain/HeightFieldTerrain.h"

namespace {

using namespace Atoll;
using namespace Atoll::ecosystem;
using namespace ecosystem_test;

Definitions twoMaterials() {
  Definitions d;
  d.materials.push_back(MaterialDefinition{"limestone", "", 1.0, 0.05, 0.0, 0.0, 2.0});
  d.materials.push_back(MaterialDefinition{"sand", "", 1.0, 0.05, 0.0, 0.0, 0.5});
  ObjectTypeDefinition coral;
  coral.name = "coral";
  coral.skeleton = SkeletonKind::Point;
  coral.fitness = "gauss(depth, 10, 3)";
  coral.survivalThreshold = 0.5;
  coral.targetSize = 15.0;
  coral.exchangeRadius = 15.0;
  d.types.push_back(coral);
  return d;
}

EcosystemSettings quiet() {
  EcosystemSettings s;
  s.spawnsPerType = 0;
  s.simulateCurrents = false;
  return s;
}

TEST(ErosionCoupling, HardnessIsTheProductOfTheFactorsWeightedByTheirCover) {
  const Definitions d = twoMaterials();
  Environment env;
  const GridGeometry g{4, 1, {0.0, 0.0}, {1.0, 1.0}};
  env.heights = Grid<float>(g, 0.0f);
  env.materials = {Grid<double>(g, 0.0), Grid<double>(g, 0.0)};
  const double half = 2.0;
  env.materials[0](1, 0) = half;  // coral covering half the ground: 2^(1/2)
  env.materials[0](2, 0) = 6.0;   // coral covering 3/4 and sand 1/2: 2^(3/4) 0.5^(1/2)
  env.materials[1](2, 0) = half;
  env.materials[0](3, 0) = -5.0;  // absorbed below zero: no cover
  const Grid<float> h = groundHardness(env, d, half);
  EXPECT_FLOAT_EQ(h(0, 0), 1.0f);
  EXPECT_NEAR(h(1, 0), std::sqrt(2.0), 1e-6);
  EXPECT_NEAR(h(2, 0), std::pow(2.0, 0.75) * std::sqrt(0.5), 1e-6);
  EXPECT_FLOAT_EQ(h(3, 0), 1.0f);
  EXPECT_THROW(groundHardness(env, d, 0.0), InputError);
  env.materials.pop_back();
  EXPECT_THROW(groundHardness(env, d, half), InputError);
}

TEST(ErosionCoupling, SedimentSuppliesItsMaterialInProportionToItsThickness) {
  Grid<float> deposit(GridGeometry{3, 1, {0.0, 0.0}, {1.0, 1.0}}, 0.0f);
  deposit(0, 0) = 2.0f;
  deposit(1, 0) = -1.0f;
  deposit(2, 0) = std::nanf("");
  const Grid<double> s = sedimentSupply(deposit, 0.25);
  EXPECT_DOUBLE_EQ(s(0, 0), 0.5);
  EXPECT_DOUBLE_EQ(s(1, 0), 0.0);
  EXPECT_DOUBLE_EQ(s(2, 0), 0.0);
  EXPECT_THROW(sedimentSupply(deposit, -1.0), InputError);
}

TEST(ErosionCoupling, AGroundSourceReachesTheSteadyStateItsDecaySets) {
  // A uniform supply s and decay k, nothing moving it: M = s / k everywhere (eq. 3.7).
  Ecosystem eco(compileDefinitions(twoMaterials()), cone(), 20.0, quiet());
  const double s = 0.2, k = 0.05;
  eco.setGroundSource(1, Grid<double>(eco.initialHeights().geometry(), s));
  eco.iterate();
  const Grid<double>& sand = eco.environment().materials[1];
  for (int j = 5; j < kSide - 5; j += 7) {
    for (int i = 5; i < kSide - 5; i += 7) EXPECT_NEAR(sand(i, j), s / k, 0.01 * s / k) << i << ", " << j;
  }
  EXPECT_DOUBLE_EQ(eco.environment().materials[0](40, 40), 0.0);
  EXPECT_THROW(eco.setGroundSource(2, {}), InputError);
  EXPECT_THROW(eco.setGroundSource(1, Grid<double>(GridGeometry{3, 3, {0.0, 0.0}, {1.0, 1.0}}, 1.0)), InputError);
  EXPECT_THROW(eco.setGroundSource(1, Grid<double>(eco.initialHeights().geometry(), -1.0)), InputError);
}

TEST(ErosionCoupling, ANewTerrainKeepsTheObjectsAndTheirAges) {
  Ecosystem eco(compileDefinitions(twoMaterials()), cone(), 20.0, quiet());
  const std::uint64_t id = eco.addObject(0, Skeleton{SkeletonKind::Point, {{400.0, 200.0}}}, true, 50.0);
  Grid<float> lowered = cone();
  for (float& v : lowered.values()) v -= 5.0f;
  eco.setTerrain(lowered);
  eco.iterate();
  EXPECT_EQ(eco.environment().baseHeights.values(), lowered.values());
  ASSERT_EQ(eco.objects().size(), 1u);
  EXPECT_EQ(eco.objects()[0].id, id);
  EXPECT_DOUBLE_EQ(eco.objects()[0].age, 51.0);
  EXPECT_THROW(eco.setTerrain(Grid<float>(GridGeometry{5, 5, {0.0, 0.0}, {kCell, kCell}}, 0.0f)), InputError);
  EXPECT_THROW(eco.addObject(0, Skeleton{SkeletonKind::Point, {{400.0, 200.0}}}, true, -1.0), InputError);
}

TEST(ErosionCoupling, AContinuedEcosystemStartsAtItsStartTimeWithTheEventsThen) {
  EcosystemSettings s = quiet();
  s.startTime = 100.0;
  GeomorphicEvent fall;
  fall.kind = EventKind::WaterLevel;
  fall.start = 50.0;
  fall.end = 60.0;
  fall.amount = -5.0;
  s.events.push_back(fall);
  Ecosystem eco(compileDefinitions(twoMaterials()), cone(), 20.0, s);
  EXPECT_DOUBLE_EQ(eco.environment().time, 100.0);
  EXPECT_DOUBLE_EQ(eco.environment().waterLevel, 15.0);
  s.startTime = -1.0;
  EXPECT_THROW(Ecosystem(compileDefinitions(twoMaterials()), cone(), 20.0, s), InputError);
}

TEST(ErosionCoupling, AHeightFieldSamplesItsHardnessBilinearly) {
  const GridGeometry g{5, 4, {10.0, 20.0}, {2.0, 2.0}};
  terrain::HeightFieldTerrain ground(Grid<float>(g, 1.0f));
  EXPECT_DOUBLE_EQ(ground.hardness(Vec3(13.0, 23.0, 0.0)), 1.0);
  Grid<float> h(g);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) h(i, j) = static_cast<float>(1.0 + 0.5 * i + 0.25 * j);
  }
  ground.setHardness(h);
  // Exact on a field linear in x and y; clamped to the grid's edges outside it.
  EXPECT_NEAR(ground.hardness(Vec3(13.0, 23.0, 0.0)), 1.0 + 0.5 * 1.5 + 0.25 * 1.5, 1e-12);
  EXPECT_NEAR(ground.hardness(Vec3(-100.0, 23.0, 0.0)), 1.0 + 0.25 * 1.5, 1e-12);
  EXPECT_NEAR(ground.hardness(Vec3(100.0, 100.0, 0.0)), 1.0 + 0.5 * 4 + 0.25 * 3, 1e-12);
  EXPECT_THROW(ground.setHardness(Grid<float>(GridGeometry{3, 3, {0.0, 0.0}, {1.0, 1.0}}, 1.0f)), InputError);
  EXPECT_THROW(ground.setHardness(Grid<float>(g, 0.0f)), InputError);
}

}  // namespace
