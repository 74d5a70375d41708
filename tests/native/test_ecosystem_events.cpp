// Geomorphic events (thesis §3.6.2) against independent truths: their progress in time, the
// environment they make (the water level adds up linearly, a subsidence changes every sample by
// ΔH t_e exp(-d²/2σ²), a storm adds its wind while it blows, temperatures shift), and what the
// objects of a cone island do with it, each against a control run without the event: a slowly
// lowered water level kills corals and new ones settle lower (Fig. 3.5), a local subsidence kills
// the corals it sinks too deep (Fig. 3.6), a storm breaks the fragile corals near it (Fig. 3.7),
// a cold spell kills what needs warm water. Runs are the same for any thread count; a cancelled
// iteration changes nothing.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <tuple>

#include "EcosystemCone.h"
#include "atoll/core/Error.h"
#include "atoll/core/Progress.h"
#include "atoll/ecosystem/Ecosystem.h"
#include "atoll/ecosystem/Variables.h"

namespace {

using namespace Atoll;
using namespace Atoll::ecosystem;
using namespace ecosystem_test;

constexpr double kLevel = 20.0;                              // L0 [m]
constexpr double kRing = (kTop - (kLevel - 10.0)) / kSlope;  // 200 m: where the cone is 10 m deep

// Corals that like 10 m of water (fitness above 0.5 within ±3.53 m of it). Sessile: Γ is flat, so
// a coral stays on the sample it settled on (the seed of highest fitness) instead of following
// its depth when the environment changes; what the environment does to it shows in who dies.
Definitions corals(const std::string& fitness = "gauss(depth, 10, 3)") {
  Definitions d;
  ObjectTypeDefinition coral;
  coral.name = "coral";
  coral.skeleton = SkeletonKind::Point;
  coral.fitness = fitness;
  coral.fitting = "1";
  coral.survivalThreshold = 0.5;
  coral.targetSize = 15.0;
  coral.exchangeRadius = 15.0;
  d.types.push_back(coral);
  return d;
}

EcosystemSettings quiet(int spawns) {
  EcosystemSettings s;
  s.spawnsPerType = spawns;
  s.simulateCurrents = false;
  return s;
}

Vec2 at(const EnvironmentalObject& o) { return o.skeleton.points.front(); }
double radiusOf(const EnvironmentalObject& o) { return Atoll::length(at(o) - kCentre); }

double meanRadius(const std::vector<EnvironmentalObject>& objects) {
  double sum = 0.0;
  for (const EnvironmentalObject& o : objects) sum += radiusOf(o);
  return objects.empty() ? 0.0 : sum / double(objects.size());
}

std::map<std::uint64_t, Vec2> positions(const Ecosystem& eco) {
  std::map<std::uint64_t, Vec2> out;
  for (const EnvironmentalObject& o : eco.objects()) out[o.id] = at(o);
  return out;
}

bool alive(const Ecosystem& eco, std::uint64_t id) {
  for (const EnvironmentalObject& o : eco.objects())
    if (o.id == id) return true;
  return false;
}

std::string fieldOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.field();
  }
  return "(no error)";
}

GeomorphicEvent waterLevel(double start, double end, double amount) {
  GeomorphicEvent e;
  e.kind = EventKind::WaterLevel;
  e.start = start;
  e.end = end;
  e.amount = amount;
  return e;
}

GeomorphicEvent subsidence(double start, double end, double amount, Vec2 centre, double sigma) {
  GeomorphicEvent e = waterLevel(start, end, amount);
  e.kind = EventKind::Subsidence;
  e.centre = centre;
  e.sigma = sigma;
  return e;
}

GeomorphicEvent storm(double start, double end, Vec2 wind, Vec2 centre, double sigma) {
  GeomorphicEvent e = subsidence(start, end, 0.0, centre, sigma);
  e.kind = EventKind::Storm;
  e.wind = wind;
  return e;
}

GeomorphicEvent temperature(double start, double end, double amount) {
  GeomorphicEvent e = waterLevel(start, end, amount);
  e.kind = EventKind::Temperature;
  return e;
}

// ---------------------------------------------------------------------------------------------
// Progress in time.

TEST(GeomorphicEvents, ProgressIsZeroBeforeOneAfterAndLinearBetween) {
  const GeomorphicEvent e = waterLevel(10.0, 30.0, -5.0);
  EXPECT_EQ(eventProgress(e, -1e9), 0.0);
  EXPECT_EQ(eventProgress(e, 9.999), 0.0);
  EXPECT_EQ(eventProgress(e, 10.0), 0.0);
  EXPECT_DOUBLE_EQ(eventProgress(e, 15.0), 0.25);
  EXPECT_DOUBLE_EQ(eventProgress(e, 20.0), 0.5);
  EXPECT_DOUBLE_EQ(eventProgress(e, 29.0), 0.95);
  EXPECT_EQ(eventProgress(e, 30.0), 1.0);
  EXPECT_EQ(eventProgress(e, 1e9), 1.0);
}

TEST(GeomorphicEvents, ASuddenEventJumpsAtItsStart) {
  const GeomorphicEvent e = waterLevel(5.0, 5.0, 2.0);
  EXPECT_EQ(eventProgress(e, 4.999), 0.0);
  EXPECT_EQ(eventProgress(e, 5.0), 1.0);
  EXPECT_EQ(eventProgress(e, 6.0), 1.0);
}

TEST(GeomorphicEvents, AStormBlowsFromItsStartToItsEnd) {
  const GeomorphicEvent e = storm(3.0, 4.0, {3.0, 0.0}, {0.0, 0.0}, 10.0);
  EXPECT_FALSE(stormBlows(e, 2.999));
  EXPECT_TRUE(stormBlows(e, 3.0));
  EXPECT_TRUE(stormBlows(e, 3.5));
  EXPECT_TRUE(stormBlows(e, 4.0));
  EXPECT_FALSE(stormBlows(e, 4.001));
  const GeomorphicEvent gust = storm(7.0, 7.0, {3.0, 0.0}, {0.0, 0.0}, 10.0);
  EXPECT_TRUE(stormBlows(gust, 7.0));
  EXPECT_FALSE(stormBlows(gust, 6.9));
  EXPECT_FALSE(stormBlows(gust, 7.1));
}

// ---------------------------------------------------------------------------------------------
// The environment the events make.

// A terrain that is not flat, so a product or a misplaced sample shows.
Grid<float> rugged() {
  Grid<float> h(GridGeometry{41, 37, {-100.0, 50.0}, {5.0, 4.0}});
  for (int j = 0; j < h.ny(); ++j) {
    for (int i = 0; i < h.nx(); ++i) h(i, j) = static_cast<float>(40.0 + 7.0 * std::sin(0.3 * i) * std::cos(0.2 * j) - 0.1 * j);
  }
  return h;
}

TEST(GeomorphicEvents, WaterLevelEventsAddUpLinearly) {
  const std::vector<GeomorphicEvent> events{waterLevel(0.0, 10.0, -3.0), waterLevel(5.0, 15.0, 5.0)};
  const Grid<float> h = rugged();
  for (double t : {-1.0, 0.0, 2.5, 5.0, 7.5, 10.0, 12.0, 15.0, 40.0}) {
    const double a = std::clamp(t / 10.0, 0.0, 1.0), b = std::clamp((t - 5.0) / 10.0, 0.0, 1.0);
    const EventEffects e = applyEvents(events, t, 12.0, 26.0, h, {});
    EXPECT_NEAR(e.waterLevel, 12.0 - 3.0 * a + 5.0 * b, 1e-12) << t;
    EXPECT_EQ(e.baseHeights.values(), h.values());
    EXPECT_EQ(e.userCurrents.size(), 0u);
    EXPECT_EQ(e.temperature, 26.0);
  }
}

TEST(GeomorphicEvents, ASubsidenceLowersEverySampleByItsGaussianFootprint) {
  const Grid<float> h = rugged();
  const Vec2 q{-23.3, 101.7};
  const double sigma = 17.0, dH = -6.0;
  const std::vector<GeomorphicEvent> events{subsidence(0.0, 10.0, dH, q, sigma)};
  const double time = 4.0, te = 0.4;
  const EventEffects e = applyEvents(events, time, 0.0, 0.0, h, {});
  int changed = 0, untouched = 0;
  for (int j = 0; j < h.ny(); ++j) {
    for (int i = 0; i < h.nx(); ++i) {
      const Vec2 p = h.geometry().position(i, j);
      const double d = std::hypot(p.x - q.x, p.y - q.y);
      if (d > 4.0 * sigma) {
        EXPECT_EQ(e.baseHeights(i, j), h(i, j)) << i << ", " << j;
        ++untouched;
        continue;
      }
      const double expected = double(h(i, j)) + dH * te * std::exp(-d * d / (2.0 * sigma * sigma));
      // Exact but for storing as float: half a float ulp of the result.
      EXPECT_NEAR(e.baseHeights(i, j), expected, 6e-8 * std::abs(expected)) << i << ", " << j;
      ++changed;
    }
  }
  EXPECT_GT(changed, 100);
  EXPECT_GT(untouched, 100);
  // Nearest sample to q sinks by almost ΔH t_e: not a product with the height.
  const int i = static_cast<int>(std::lround((q.x + 100.0) / 5.0)), j = static_cast<int>(std::lround((q.y - 50.0) / 4.0));
  EXPECT_NEAR(e.baseHeights(i, j) - h(i, j), dH * te, 0.05);
  // Before the start nothing moves; an uplift raises; two add up.
  EXPECT_EQ(applyEvents(events, -1.0, 0.0, 0.0, h, {}).baseHeights.values(), h.values());
  const std::vector<GeomorphicEvent> both{subsidence(0.0, 10.0, dH, q, sigma), subsidence(0.0, 0.0, 2.0, q, sigma)};
  EXPECT_NEAR(applyEvents(both, 20.0, 0.0, 0.0, h, {}).baseHeights(i, j) - h(i, j), (dH + 2.0) * 0.994, 0.1);
}

TEST(GeomorphicEvents, AStormAddsItsWindOnlyWhileItBlows) {
  const Grid<float> h = rugged();
  Grid<Vec2> user(h.geometry(), Vec2{1.0, 0.5});
  const Vec2 q{0.0, 118.0}, wind{3.0, -1.0};  // sample (20, 17)
  const double sigma = 12.0;
  const std::vector<GeomorphicEvent> events{storm(2.0, 5.0, wind, q, sigma)};
  for (double t : {2.0, 3.3, 5.0}) {
    const EventEffects e = applyEvents(events, t, 0.0, 0.0, h, user);
    ASSERT_EQ(e.userCurrents.size(), h.size());
    double strongest = 0.0;
    for (int j = 0; j < h.ny(); ++j) {
      for (int i = 0; i < h.nx(); ++i) {
        const Vec2 p = h.geometry().position(i, j);
        const double d = std::hypot(p.x - q.x, p.y - q.y);
        const double G = d > 4.0 * sigma ? 0.0 : std::exp(-d * d / (2.0 * sigma * sigma));  // G(0) = 1
        EXPECT_NEAR(e.userCurrents(i, j).x, 1.0 + 3.0 * G, 1e-12);
        EXPECT_NEAR(e.userCurrents(i, j).y, 0.5 - 1.0 * G, 1e-12);
        strongest = std::max(strongest, G);
      }
    }
    EXPECT_EQ(strongest, 1.0);  // q is a sample: the full v_wind there, whatever t_e
    EXPECT_EQ(e.baseHeights.values(), h.values());
  }
  for (double t : {1.9, 5.1, 100.0}) EXPECT_EQ(applyEvents(events, t, 0.0, 0.0, h, user).userCurrents.values(), user.values());
  // Without user currents: none until the storm blows, then the storm's alone.
  EXPECT_EQ(applyEvents(events, 1.0, 0.0, 0.0, h, {}).userCurrents.size(), 0u);
  const EventEffects e = applyEvents(events, 3.0, 0.0, 0.0, h, {});
  ASSERT_EQ(e.userCurrents.size(), h.size());
  EXPECT_EQ(e.userCurrents(20, 17), (Vec2{3.0, -1.0}));
  EXPECT_EQ(e.userCurrents(0, 0), (Vec2{0.0, 0.0}));
}

TEST(GeomorphicEvents, TemperatureEventsShiftTheSurfaceTemperature) {
  const std::vector<GeomorphicEvent> events{temperature(0.0, 4.0, -4.0), temperature(10.0, 10.0, 1.5)};
  const Grid<float> h = rugged();
  EXPECT_EQ(applyEvents(events, -1.0, 5.0, 26.0, h, {}).temperature, 26.0);
  EXPECT_DOUBLE_EQ(applyEvents(events, 1.0, 5.0, 26.0, h, {}).temperature, 25.0);
  EXPECT_DOUBLE_EQ(applyEvents(events, 4.0, 5.0, 26.0, h, {}).temperature, 22.0);
  EXPECT_DOUBLE_EQ(applyEvents(events, 10.0, 5.0, 26.0, h, {}).temperature, 23.5);
  EXPECT_EQ(applyEvents(events, 10.0, 5.0, 26.0, h, {}).waterLevel, 5.0);
}

TEST(GeomorphicEvents, BadEventsNameTheirField) {
  const Grid<float> h = rugged();
  auto applied = [&](GeomorphicEvent bad) {
    return fieldOf([&] { (void)applyEvents({waterLevel(0, 1, 1), bad}, 0.0, 0.0, 0.0, h, {}); });
  };
  EXPECT_EQ(applied(waterLevel(2.0, 1.0, 1.0)), "events[1].end");
  EXPECT_EQ(applied(waterLevel(NAN, 1.0, 1.0)), "events[1].start");
  EXPECT_EQ(applied(waterLevel(0.0, INFINITY, 1.0)), "events[1].end");
  EXPECT_EQ(applied(waterLevel(0.0, 1.0, NAN)), "events[1].amount");
  EXPECT_EQ(applied(subsidence(0.0, 1.0, -1.0, {0.0, 0.0}, 0.0)), "events[1].sigma");
  EXPECT_EQ(applied(subsidence(0.0, 1.0, -1.0, {NAN, 0.0}, 5.0)), "events[1].centre");
  EXPECT_EQ(applied(storm(0.0, 1.0, {INFINITY, 0.0}, {0.0, 0.0}, 5.0)), "events[1].wind");
  EXPECT_EQ(applied(storm(0.0, 1.0, {1.0, 0.0}, {0.0, 0.0}, -5.0)), "events[1].sigma");
  GeomorphicEvent unknown = waterLevel(0, 1, 1);
  unknown.kind = static_cast<EventKind>(9);
  EXPECT_EQ(applied(unknown), "events[1].kind");
  EXPECT_EQ(applied(temperature(0.0, 1.0, -2.0)), "(no error)");  // sigma unused
  EXPECT_EQ(fieldOf([&] { validateEvent(waterLevel(1.0, 0.0, 0.0)); }), "end");
  EXPECT_EQ(fieldOf([&] { (void)applyEvents({}, 0.0, 0.0, 0.0, h, Grid<Vec2>(GridGeometry{2, 2, {}, {1, 1}})); }), "currents");

  const CompiledDefinitions defs = compileDefinitions(corals());
  EcosystemSettings s = quiet(1);
  s.events = {waterLevel(0, 1, -1), subsidence(0.0, 1.0, -1.0, {0.0, 0.0}, 0.0)};
  EXPECT_EQ(fieldOf([&] { Ecosystem(defs, cone(), kLevel, s); }), "events[1].sigma");
  s.events.clear();
  s.temperatureLapse = -1.0;
  EXPECT_EQ(fieldOf([&] { Ecosystem(defs, cone(), kLevel, s); }), "temperature_lapse");
  s.temperatureLapse = 0.02;
  s.surfaceTemperature = NAN;
  EXPECT_EQ(fieldOf([&] { Ecosystem(defs, cone(), kLevel, s); }), "surface_temperature");
  Ecosystem eco(defs, cone(), kLevel, quiet(1));
  eco.addEvent(waterLevel(0, 1, -1));
  EXPECT_EQ(fieldOf([&] { eco.addEvent(waterLevel(3.0, 2.0, 1.0)); }), "events[1].end");
  EXPECT_EQ(eco.settings().events.size(), 1u);
}

// ---------------------------------------------------------------------------------------------
// The ecosystem applies them.

TEST(GeomorphicEvents, TheEcosystemAppliesTheEventsAtTheStartOfEachIteration) {
  EcosystemSettings s = quiet(0);
  s.events = {waterLevel(1.0, 3.0, -4.0), subsidence(0.0, 0.0, -5.0, kCentre, 50.0), temperature(0.0, 2.0, -2.0)};
  Ecosystem eco(compileDefinitions(corals()), cone(), kLevel, s);
  // The constructor applies them at time 0.
  EXPECT_EQ(eco.environment().waterLevel, kLevel);
  EXPECT_NEAR(eco.environment().baseHeights(40, 40), kTop - 5.0, 1e-5);
  EXPECT_NEAR(eco.environment().heights(40, 40), kTop - 5.0, 1e-5);
  EXPECT_EQ(eco.initialHeights()(40, 40), float(kTop));
  EXPECT_EQ(eco.environment().temperature, 26.0);
  const std::vector<double> expectedLevel{20.0, 20.0, 18.0, 16.0, 16.0};
  const std::vector<double> expectedTemperature{26.0, 25.0, 24.0, 24.0, 24.0};
  for (std::size_t k = 0; k < expectedLevel.size(); ++k) {
    eco.iterate();
    EXPECT_DOUBLE_EQ(eco.environment().waterLevel, expectedLevel[k]) << k;
    EXPECT_DOUBLE_EQ(eco.environment().temperature, expectedTemperature[k]) << k;
  }
  // setWaterLevel moves L0: the events still apply on top of it.
  eco.setWaterLevel(30.0);
  EXPECT_EQ(eco.initialWaterLevel(), 30.0);
  eco.iterate();
  EXPECT_DOUBLE_EQ(eco.environment().waterLevel, 26.0);
  // An event added between iterations (time is now 6): sudden +1 m.
  eco.addEvent(waterLevel(6.0, 6.0, 1.0));
  eco.iterate();
  EXPECT_DOUBLE_EQ(eco.environment().waterLevel, 27.0);
}

TEST(GeomorphicEvents, TheTemperatureVariableIsTheSurfaceTemperatureLessTheLapsePerMetreOfDepth) {
  ASSERT_EQ(kBuiltinVariableCount, 14u);
  EXPECT_EQ(builtinVariables()[variableIndex(Builtin::Temperature)].name, "temperature");
  EcosystemSettings s = quiet(0);
  s.surfaceTemperature = 27.0;
  s.temperatureLapse = 0.05;
  s.events = {temperature(0.0, 0.0, -3.0)};
  Ecosystem eco(compileDefinitions(corals("temperature")), cone(), kLevel, s);
  const Grid<double> t = eco.fitnessMap(0);
  const Environment& env = eco.environment();
  int land = 0, water = 0;
  for (int j = 0; j < kSide; ++j) {
    for (int i = 0; i < kSide; ++i) {
      const double depth = kLevel - double(env.heights(i, j));
      EXPECT_NEAR(t(i, j), 24.0 - 0.05 * std::max(0.0, depth), 1e-9);
      (depth > 0.0 ? water : land)++;
    }
  }
  EXPECT_GT(land, 100);
  EXPECT_GT(water, 100);
}

// Fig. 3.5: the water level drops 8 m over 8 iterations (1 m each). Corals settled 10 m deep are
// too shallow once it has dropped 3.5 m more than when they settled: each generation dies four
// iterations after it settled, and each new one settles 4 m further out (ΔL / slope).
TEST(GeomorphicEvents, ASlowlyLoweredWaterLevelKillsCoralsProgressivelyAndNewOnesSettleLower) {
  auto run = [](bool lowered) {
    EcosystemSettings s = quiet(4);
    if (lowered) s.events = {waterLevel(3.0, 11.0, -8.0)};
    Ecosystem eco(compileDefinitions(corals()), cone(), kLevel, s);
    struct Step {
      double level, meanRadius, newRadius;
      int died, spawned;
    };
    std::vector<Step> steps;
    for (int k = 0; k < 13; ++k) {
      const std::map<std::uint64_t, Vec2> before = positions(eco);
      const IterationReport r = eco.iterate();
      double sum = 0.0;
      int fresh = 0;
      for (const EnvironmentalObject& o : eco.objects()) {
        if (!before.count(o.id)) sum += radiusOf(o), ++fresh;
      }
      steps.push_back({eco.environment().waterLevel, meanRadius(eco.objects()), fresh ? sum / fresh : 0.0, r.died, r.spawned});
    }
    return steps;
  };
  const auto event = run(true), control = run(false);
  for (std::size_t k = 0; k < event.size(); ++k)
    std::printf(
        "  iteration %zu (time %zu): L %.0f m, died %d, spawned %d, new at r %.1f m, mean r %.1f m | control: died %d, "
        "mean r %.1f m\n",
        k, k, event[k].level, event[k].died, event[k].spawned, event[k].newRadius, event[k].meanRadius, control[k].died,
        control[k].meanRadius);
  // Control: nobody dies, all stay on the 200 m ring (within the samples nearest to it).
  for (const auto& c : control) {
    EXPECT_EQ(c.died, 0);
    EXPECT_NEAR(c.meanRadius, kRing, 0.3 * kCell);
  }
  // The event: the new corals settle where the cone is 10 m under the water of the time...
  int dyingIterations = 0, deaths = 0;
  for (std::size_t k = 3; k <= 11; ++k) {
    ASSERT_GT(event[k].spawned, 0) << k;
    EXPECT_NEAR(event[k].newRadius, ringRadius(event[k].level, 10.0), kCell) << k;
    // ...the mean radius grows every iteration while the water drops...
    if (k > 3) {
      EXPECT_GT(event[k].meanRadius, event[k - 1].meanRadius) << k;
    }
    dyingIterations += event[k].died > 0;
    deaths += event[k].died;
  }
  // ...and the corals die generation after generation, not all at once.
  EXPECT_GE(dyingIterations, 5);
  EXPECT_GT(deaths, 24);
  for (std::size_t k = 3; k < 7; ++k) EXPECT_EQ(event[k].died, 0) << k;      // 3 m lower: still alive
  EXPECT_GT(event.back().meanRadius, ringRadius(12.0, 10.0) - 2.0 * kCell);  // 232 m at the end
  EXPECT_GT(event.back().meanRadius, control.back().meanRadius + 2.0 * kCell);
}

// Fig. 3.6: a subsidence of 10 m centred on the ring on the +x side. A coral there sinks to 20 m
// (fitness 0.004); the depth changes by 10 G(d), past the 3.53 m the corals bear within
// d = σ sqrt(2 ln(10 / 3.53)) = 1.44 σ; the other side of the cone, 400 m away, does not move.
TEST(GeomorphicEvents, ALocalSubsidenceKillsTheCoralsItSinksTooDeep) {
  const double sigma = kRing / 3.0;
  const Vec2 q = kCentre + Vec2{kRing, 0.0};
  auto run = [&](bool sinking) {
    EcosystemSettings s = quiet(8);
    if (sinking) s.events = {subsidence(4.0, 4.0, -10.0, q, sigma)};
    Ecosystem eco(compileDefinitions(corals()), cone(), kLevel, s);
    for (int k = 0; k < 4; ++k) eco.iterate();
    const std::map<std::uint64_t, Vec2> settled = positions(eco);
    for (int k = 0; k < 2; ++k) eco.iterate();
    int nearAlive = 0, nearDead = 0, farAlive = 0, farDead = 0;
    for (const auto& [id, p] : settled) {
      const double d = Atoll::length(p - q);
      if (d < 1.2 * sigma) (alive(eco, id) ? nearAlive : nearDead)++;
      if (d > 4.0 * sigma) (alive(eco, id) ? farAlive : farDead)++;
    }
    std::printf("  %s: %zu settled; within 1.2 sigma of q: %d died, %d alive; beyond 4 sigma: %d died, %d alive\n",
                sinking ? "subsidence" : "control", settled.size(), nearDead, nearAlive, farDead, farAlive);
    return std::array<int, 4>{nearAlive, nearDead, farAlive, farDead};
  };
  const auto event = run(true), control = run(false);
  EXPECT_GE(event[1], 3);  // near: died
  EXPECT_EQ(event[0], 0);
  EXPECT_GE(event[2], 6);  // far: alive
  EXPECT_EQ(event[3], 0);
  EXPECT_EQ(control[1] + control[3], 0);
  EXPECT_EQ(control[0], event[1]);  // the same corals, alive without the subsidence
}

// Fig. 3.7: a storm of 3 m/s on the +x side for two iterations. Fragile corals break where the
// current passes 1.75 m/s (1 - smoothstep(1, 2.5, speed) < 0.5): within d = σ sqrt(2 ln(3/1.75))
// = 1.04 σ of the epicentre; the far side feels nothing.
TEST(GeomorphicEvents, AStormBreaksTheFragileCoralsNearItsEpicentre) {
  const double sigma = kRing / 3.0;
  const Vec2 q = kCentre + Vec2{kRing, 0.0};
  auto run = [&](bool blowing) {
    EcosystemSettings s = quiet(8);
    if (blowing) s.events = {storm(4.0, 5.0, {3.0, 0.0}, q, sigma)};
    Ecosystem eco(compileDefinitions(corals("gauss(depth, 10, 3) * (1 - smoothstep(1, 2.5, speed))")), cone(), kLevel, s);
    for (int k = 0; k < 4; ++k) eco.iterate();
    const std::map<std::uint64_t, Vec2> settled = positions(eco);
    eco.iterate();
    const double strongest = [&] {
      double m = 0.0;
      for (const Vec2& v : eco.environment().currents.values()) m = std::max(m, Atoll::length(v));
      return m;
    }();
    for (int k = 0; k < 3; ++k) eco.iterate();  // the storm ends at 5, then calm
    const double after = [&] {
      double m = 0.0;
      for (const Vec2& v : eco.environment().currents.values()) m = std::max(m, Atoll::length(v));
      return m;
    }();
    int nearAlive = 0, nearDead = 0, farAlive = 0, farDead = 0;
    for (const auto& [id, p] : settled) {
      const double d = Atoll::length(p - q);
      if (d < 0.9 * sigma) (alive(eco, id) ? nearAlive : nearDead)++;
      if (d > 4.0 * sigma) (alive(eco, id) ? farAlive : farDead)++;
    }
    std::printf(
        "  %s: %zu settled, strongest current %.2f m/s during, %.2f after; within 0.9 sigma: %d died, %d alive; "
        "beyond 4 sigma: %d died, %d alive\n",
        blowing ? "storm" : "control", settled.size(), strongest, after, nearDead, nearAlive, farDead, farAlive);
    return std::array<double, 6>{double(nearAlive), double(nearDead), double(farAlive), double(farDead), strongest, after};
  };
  const auto event = run(true), control = run(false);
  EXPECT_GE(event[1], 2);  // near: broken
  EXPECT_EQ(event[0], 0);
  EXPECT_GE(event[2], 6);  // far: untouched
  EXPECT_EQ(event[3], 0);
  EXPECT_EQ(control[1] + control[3], 0);
  EXPECT_NEAR(event[4], 3.0, 1e-9);  // the full v_wind at the epicentre while it blows
  EXPECT_EQ(event[5], 0.0);          // and nothing once it has passed
  EXPECT_EQ(control[4], 0.0);
}

// A type that needs warm water: smoothstep(24, 26, T) is 0.97 at 10 m under 26 °C water (25.8 °C)
// and 0 after a -4 °C cold spell (21.8 °C).
TEST(GeomorphicEvents, ACoolingKillsWhatNeedsWarmWater) {
  auto run = [](bool cooling) {
    EcosystemSettings s = quiet(6);
    if (cooling) s.events = {temperature(3.0, 5.0, -4.0)};
    Ecosystem eco(compileDefinitions(corals("gauss(depth, 10, 3) * smoothstep(24, 26, temperature)")), cone(), kLevel, s);
    for (int k = 0; k < 3; ++k) eco.iterate();
    const std::size_t settled = eco.objects().size();
    int died = 0;
    for (int k = 0; k < 4; ++k) died += eco.iterate().died;
    std::printf("  %s: %zu settled, %d died, %zu alive, surface %.1f C\n", cooling ? "cooling" : "control", settled, died,
                eco.objects().size(), eco.environment().temperature);
    return std::make_tuple(settled, died, eco.objects().size());
  };
  const auto event = run(true), control = run(false);
  ASSERT_GE(std::get<0>(event), 12u);
  EXPECT_GE(std::get<1>(event), static_cast<int>(std::get<0>(event)));  // every coral settled, and the later ones
  EXPECT_EQ(std::get<2>(event), 0u);
  EXPECT_EQ(std::get<1>(control), 0);
  EXPECT_GE(std::get<2>(control), std::get<0>(control));
}

// ---------------------------------------------------------------------------------------------
// Determinism and cancellation.

EcosystemSettings stormy(int spawns) {
  EcosystemSettings s = quiet(spawns);
  s.simulateCurrents = true;
  s.events = {waterLevel(1.0, 4.0, -3.0), subsidence(2.0, 3.0, -6.0, {250.0, 300.0}, 60.0),
              storm(1.0, 2.0, {0.0, 2.0}, {500.0, 400.0}, 80.0), temperature(0.0, 3.0, -1.0)};
  return s;
}

TEST(GeomorphicEvents, RunsWithEventsAreTheSameForAnyThreadCount) {
  auto run = [](int threads) {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    Definitions d = corals("gauss(depth, 10, 3) * (1 - smoothstep(1, 2.5, speed)) * smoothstep(20, 26, temperature)");
    d.types[0].fitting = "";
    Ecosystem eco(compileDefinitions(d), cone(), kLevel, stormy(3));
    for (int k = 0; k < 5; ++k) eco.iterate();
    return std::make_tuple(eco.objects(), eco.environment().heights.values(), eco.environment().currents.values());
  };
  const auto one = run(1), two = run(2);
  ASSERT_EQ(std::get<0>(one).size(), std::get<0>(two).size());
  for (std::size_t k = 0; k < std::get<0>(one).size(); ++k)
    EXPECT_EQ(std::get<0>(one)[k].skeleton.points, std::get<0>(two)[k].skeleton.points);
  EXPECT_EQ(std::get<1>(one), std::get<1>(two));
  EXPECT_EQ(std::get<2>(one), std::get<2>(two));
}

TEST(GeomorphicEvents, ACancelledIterationWithEventsChangesNothing) {
  Ecosystem eco(compileDefinitions(corals()), cone(), kLevel, stormy(2));
  eco.iterate();  // time 1 now: the next iteration would start the water-level change and the storm
  const Environment env = eco.environment();
  const auto objects = eco.objects();
  JobControl job;
  job.cancel();
  EXPECT_THROW(eco.iterate(&job), Cancelled);
  const Environment& now = eco.environment();
  EXPECT_EQ(now.waterLevel, env.waterLevel);
  EXPECT_EQ(now.temperature, env.temperature);
  EXPECT_EQ(now.time, env.time);
  EXPECT_EQ(now.baseHeights.values(), env.baseHeights.values());
  EXPECT_EQ(now.heights.values(), env.heights.values());
  EXPECT_EQ(now.userCurrents.values(), env.userCurrents.values());
  EXPECT_EQ(now.currents.values(), env.currents.values());
  ASSERT_EQ(eco.objects().size(), objects.size());
  for (std::size_t k = 0; k < objects.size(); ++k) EXPECT_EQ(eco.objects()[k].skeleton.points, objects[k].skeleton.points);
  // Run for real, the events show.
  eco.iterate();
  EXPECT_DOUBLE_EQ(eco.environment().waterLevel, kLevel);                              // t_e = 0 at the start of the change
  EXPECT_EQ(eco.environment().userCurrents.size(), eco.environment().heights.size());  // the storm blows
  eco.iterate();
  EXPECT_DOUBLE_EQ(eco.environment().waterLevel, kLevel - 1.0);
}

}  // namespace
