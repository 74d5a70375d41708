// Particle erosion against the closed forms of thesis §5.4 (eq. 5.3-5.10) and the mass balance.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <numbers>

#include "atoll/core/Error.h"
#include "atoll/core/Random.h"
#include "atoll/erosion/Erosion.h"
#include "atoll/erosion/ParticlePhysics.h"
#include "atoll/pipeline/SceneRun.h"

using namespace Atoll;
using namespace Atoll::erosion;

namespace {

// An independent, exactly conserving test terrain: the plane z = level over a square, whose
// matter volume changes by exactly what is applied.
class PlaneGround final : public terrain::ErodibleTerrain {
 public:
  explicit PlaneGround(double level = 0.0, double half = 100.0) : level_(level), half_(half) {}
  double contactVolume(double radius) const override { return halfSphereVolume(radius); }
  Box3 bounds() const override { return {Vec3(-half_, -half_, level_ - 10), Vec3(half_, half_, level_ + 1000)}; }
  bool inside(const Vec3& p) const override { return p.z < level_; }
  std::optional<terrain::GroundHit> intersect(const Vec3& a, const Vec3& b) const override {
    if (b.z >= level_ || a.z < level_) return std::nullopt;
    const double t = (a.z - level_) / (a.z - b.z);
    return terrain::GroundHit{a + (b - a) * t, Vec3(0, 0, 1), t};
  }
  Vec3 normal(const Vec3&) const override { return {0, 0, 1}; }
  double applyChange(const Vec3&, double, double volume) override {
    volume_ += volume;
    ++changes_;
    return volume;
  }
  double matterVolume() const override { return volume_; }
  std::string name() const override { return "test plane"; }
  terrain::TerrainState state(const Grid3Geometry&) const override { return {}; }
  int changes() const { return changes_; }

 private:
  double level_, half_;
  double volume_ = 1e6;
  int changes_ = 0;
};

// Drops particles from height h at random XY with a random horizontal velocity.
class DropEmitter final : public Emitter {
 public:
  explicit DropEmitter(double height) : height_(height) {}
  Emission emit(const GroundQuery&, std::uint64_t seed, int iteration, int index) const override {
    RandomStream r(seed, static_cast<std::uint64_t>(iteration), static_cast<std::uint64_t>(index));
    return {Vec3(r.uniform(-50, 50), r.uniform(-50, 50), height_), Vec3(r.uniform(-2, 2), r.uniform(-2, 2), 0)};
  }

 private:
  double height_;
};

}  // namespace

TEST(ErosionPhysics, StokesSettlingVelocity) {
  // eq. 5.9 for a 0.1 mm quartz grain in water: 2/9 g r^2 (rho_p - rho_f) / mu
  const double ws = settlingVelocity(9.81, 1e-4, 2650, 1000, 1e-3, 1.0);
  EXPECT_NEAR(ws, -2.0 / 9.0 * 9.81 * 1e-8 * 1650 / 1e-3, 1e-15);
  EXPECT_NEAR(ws, -0.03597, 1e-5);
  // lighter than the fluid: it rises; neutral: it stays
  EXPECT_GT(settlingVelocity(9.81, 1e-4, 500, 1000, 1e-3, 1.0), 0.0);
  EXPECT_EQ(settlingVelocity(9.81, 1e-4, 1000, 1000, 1e-3, 1.0), 0.0);
  // scales with r^2 and 1/mu
  EXPECT_NEAR(settlingVelocity(9.81, 2e-4, 2650, 1000, 1e-3, 1.0) / ws, 4.0, 1e-12);
  EXPECT_NEAR(settlingVelocity(9.81, 1e-4, 2650, 1000, 2e-3, 1.0) / ws, 0.5, 1e-12);
}

TEST(ErosionPhysics, BuoyancyChangesSignWithDensity) {
  EXPECT_NEAR(buoyantAcceleration(9.81, 2000, 1000), -4.905, 1e-12);      // sinks in water
  EXPECT_NEAR(buoyantAcceleration(9.81, 500, 1000), 9.81, 1e-12);         // floats up
  EXPECT_EQ(buoyantAcceleration(9.81, 1000, 1000), 0.0);                  // neutral
  EXPECT_NEAR(buoyantAcceleration(9.81, 1000, 1), -9.81 * 0.999, 1e-12);  // a droplet in air
}

TEST(ErosionPhysics, RichardsonZakiFactor) {
  EXPECT_DOUBLE_EQ(hinderedSettling(0, 2), 1.0);
  EXPECT_DOUBLE_EQ(hinderedSettling(2, 2), 0.0);
  EXPECT_DOUBLE_EQ(hinderedSettling(1, 2), 1.0 - 1.0 / 32.0);  // n = 5
  EXPECT_DOUBLE_EQ(hinderedSettling(1, 2, 4.0), 1.0 - 1.0 / 16.0);
}

TEST(ErosionPhysics, ShearStressAndErosionRate) {
  EXPECT_NEAR(shearStress(4.0, 1.0, 0.5), 2.0, 1e-15);                      // tau = (v / l)^(1/2)
  EXPECT_EQ(erosionRate(2.0, 3.0, 1.0, 1.0), 4.0);                          // K (tau - tau_c)
  EXPECT_EQ(erosionRate(2.0, 0.5, 1.0, 1.0), 0.0);                          // below the critical stress: nothing
  EXPECT_EQ(erosionRate(2.0, 3.0, 1.0, 2.0), 1.0);                          // harder rock: later and slower
  EXPECT_NEAR(halfSphereVolume(1.0), 2.0 * std::numbers::pi / 3.0, 1e-15);  // eq. 5.5
}

TEST(ErosionPhysics, RestitutionScalesTheNormalVelocity) {
  const Vec3 n(0, 0, 1);
  for (double cor : {0.0, 0.3, 0.9, 1.0}) {
    const Vec3 v(3, -1, -4);
    const Vec3 after = bounce(v, n, cor);
    EXPECT_NEAR(after.z, 4.0 * cor, 1e-12);
    EXPECT_NEAR(after.x, 3.0, 1e-12);
    const double energy = glm::dot(after, after) / glm::dot(v, v);
    EXPECT_NEAR(energy, (9.0 + 1.0 + 16.0 * cor * cor) / 26.0, 1e-12);
  }
  EXPECT_EQ(bounce(Vec3(0, 0, 2), n, 0.5), Vec3(0, 0, 2));  // leaving the ground: unchanged
}

TEST(Erosion, FreeFallReachesTheGroundOnTime) {
  PlaneGround ground;
  ErosionParams p;
  p.air.drag = 0.0;
  p.particle.grainRadius = 1e-9;  // no settling drift
  p.particlesPerIteration = 1;
  p.iterations = 1;
  p.timeStep = 0.01;
  p.recordTrajectories = 1;
  class Still final : public Emitter {
   public:
    Emission emit(const GroundQuery&, std::uint64_t, int, int) const override { return {Vec3(0, 0, 20), Vec3(0)}; }
  } still;
  p.waterLevel = -1000;
  const ErosionReport r = erode(ground, p, still);
  ASSERT_EQ(r.trajectories.size(), 1u);
  // the first contact comes after t = sqrt(2 h / g') steps, g' = g (1 - rho_air / rho_p)
  const double g = 9.81 * (1.0 - 1.0 / 1000.0);
  const int expected = static_cast<int>(std::ceil(std::sqrt(2 * 20 / g) / p.timeStep));
  int firstContact = 0;
  for (std::size_t k = 1; k < r.trajectories[0].size(); ++k)
    if (r.trajectories[0][k].z < 1e-2) {
      firstContact = static_cast<int>(k);
      break;
    }
  EXPECT_NEAR(firstContact, expected, 1);
}

TEST(Erosion, MatterIsConserved) {
  PlaneGround ground;
  ErosionParams p;
  p.particlesPerIteration = 200;
  p.iterations = 3;
  p.particle.erosionFactor = 0.5;
  p.particle.depositionFactor = 0.3;
  p.particle.capacityFactor = 2.0;
  p.particle.density = 2000.0;  // sinks in the water layer too
  p.waterLevel = 5.0;
  const ErosionReport r = erode(ground, p, DropEmitter(30.0));
  EXPECT_EQ(r.particles, 600u);
  EXPECT_GT(r.detached, 0.0);
  EXPECT_GT(r.deposited, 0.0);
  EXPECT_NEAR(r.particleBalance(), 0.0, 1e-9 * r.detached);
  EXPECT_NEAR(r.terrainBalance(), 0.0, 1e-9 * r.volumeBefore);
  EXPECT_EQ(r.notApplied, 0.0);
  EXPECT_NEAR(r.detached, r.deposited + r.suspended + r.lost, 1e-9 * r.detached);
}

TEST(Erosion, NeutralParticlesStaySuspendedInWater) {
  // a raindrop (1000 kg/m^3) entering the sea is neutrally buoyant: it drifts, it does not settle
  PlaneGround ground;
  ErosionParams p;
  p.particlesPerIteration = 50;
  p.iterations = 1;
  p.waterLevel = 50.0;
  p.maxSteps = 300;
  p.particle.initialLoad = 0.5;
  const ErosionReport r = erode(ground, p, DropEmitter(60.0));
  EXPECT_EQ(r.contacts, 0u);
  EXPECT_GT(r.suspended, 0.0);
}

TEST(Erosion, SameResultWhateverTheThreadCount) {
  auto run = [](int threads) {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    PlaneGround ground;
    ErosionParams p;
    p.particlesPerIteration = 300;
    p.iterations = 2;
    p.seed = 7;
    const ErosionReport r = erode(ground, p, DropEmitter(15.0));
    return std::make_tuple(r.detached, r.deposited, r.steps, ground.matterVolume());
  };
  EXPECT_EQ(run(1), run(2));
}

TEST(Erosion, BadParametersAreNamed) {
  PlaneGround ground;
  DropEmitter e(10);
  auto message = [&](auto mutate) {
    ErosionParams p;
    mutate(p);
    try {
      erode(ground, p, e);
    } catch (const InputError& err) {
      return std::string(err.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([](ErosionParams& p) { p.particle.radius = -1; }).find("erosion.particle.radius"), std::string::npos);
  EXPECT_NE(message([](ErosionParams& p) { p.particle.density = NAN; }).find("erosion.particle.density"), std::string::npos);
  EXPECT_NE(message([](ErosionParams& p) { p.particle.restitution = 1.5; }).find("erosion.particle.restitution"),
            std::string::npos);
  EXPECT_NE(message([](ErosionParams& p) { p.particlesPerIteration = 1000000000; }).find("erosion.particles"), std::string::npos);
  EXPECT_NE(message([](ErosionParams& p) { p.timeStep = 0; }).find("erosion.time_step"), std::string::npos);
  EXPECT_NE(message([](ErosionParams& p) { p.water.viscosity = 0; }).find("erosion.water.viscosity"), std::string::npos);
}

TEST(Erosion, CancelStops) {
  PlaneGround ground;
  ErosionParams p;
  JobControl job;
  job.cancel();
  EXPECT_THROW(erode(ground, p, DropEmitter(10), nullptr, nullptr, &job), Cancelled);
}

TEST(Erosion, TiledApplicationIsBitIdenticalOnOneAndEightThreads) {
  // Eight threads on any machine (oversubscribed on small ones): the concurrent tiles interleave
  // in many ways, the terrain must not notice. One preset per representation that tiles.
  const char* scenes[] = {
      R"({"erosion": {"preset": "rain", "particles": 300, "iterations": 2, "terrain": {"cells": [64, 64]}}})",
      R"({"erosion": {"preset": "rain", "particles": 300, "iterations": 2,
                      "terrain": {"representation": "layered", "cells": [64, 64]}}})",
      R"({"erosion": {"preset": "coastal", "particles": 200, "iterations": 2, "terrain": {"cells": [48, 48, 16]}}})",
      R"({"erosion": {"preset": "karst", "particles": 300, "iterations": 3, "terrain": {"cells": [40, 40, 20]}}})"};
  for (const char* scene : scenes) {
    auto run = [&](int threads) {
      ErosionOutcome o;
      tbb::global_control workers(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
      tbb::task_arena arena(threads);
      arena.execute([&] { o = pipeline::runErosionScene(scene); });
      return o;
    };
    const ErosionOutcome a = run(1), b = run(8);
    EXPECT_EQ(a.report.detached, b.report.detached) << scene;
    EXPECT_EQ(a.report.notApplied, b.report.notApplied) << scene;
    EXPECT_EQ(a.report.volumeAfter, b.report.volumeAfter) << scene;
    EXPECT_EQ(a.mesh.positions, b.mesh.positions) << scene;
    if (a.height) EXPECT_EQ(a.height->values(), b.height->values()) << scene;
    if (a.density) EXPECT_EQ(a.density->values(), b.density->values()) << scene;
  }
}
