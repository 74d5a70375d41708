// The "ecosystem" scene section: its reader (defaults, every key, errors at their JSON path),
// its synthetic terrains' closed forms, the resolved section read back, and a short run.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "atoll/core/Error.h"
#include "atoll/io/EcosystemDefinitions.h"
#include "atoll/io/EcosystemFiles.h"
#include "atoll/io/Presets.h"
#include "atoll/io/scene/Document.h"
#include "atoll/io/scene/EcosystemSection.h"
#include "atoll/pipeline/EcosystemRun.h"
#include "atoll/pipeline/SceneRun.h"

namespace {

using namespace Atoll;
using io::json;

// Two types: a coral colony living at 10 m of depth, a reef curve.
json definitions() {
  return json::parse(R"json({
    "schema": "atoll.ecosystem-definitions", "version": 1,
    "materials": {"sand": {"diffusion": 0.5, "decay": 0.1}},
    "types": {
      "coral": {"skeleton": "point", "fitness": "gauss(depth, 10, 3)", "target_radius": 2.0, "color": [1, 0, 0]},
      "reef": {"skeleton": "curve", "fitness": "gauss(depth, 3, 2)", "target_length": 20.0}
    }})json");
}

json section(json extra = json::object()) {
  json s = {{"definitions", definitions()}, {"terrain", {{"initial", "cone"}}}};
  s.merge_patch(extra);
  return s;
}

std::string refusal(const json& s) {
  try {
    io::readEcosystemSection(s);
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(EcosystemSection, DefaultsAreTheDefaultLibraryOnTheIsland) {
  const io::EcosystemSpec s = io::readEcosystemSection(json::object());
  EXPECT_EQ(s.definitionsSource, "default");
  EXPECT_EQ(s.definitions.definitions, io::readDefinitions(io::defaultEcosystemDefinitions()));
  EXPECT_EQ(s.terrain.source, io::EcosystemTerrainSource::Island);
  EXPECT_EQ(io::ecosystemInput(s), "island");
  EXPECT_FALSE(s.waterLevel);
  EXPECT_EQ(s.iterations, 10);
  EXPECT_EQ(s.seed, 0u);
  EXPECT_TRUE(s.objects.empty());
  EXPECT_TRUE(s.settings.events.empty());
  EXPECT_EQ(io::readEcosystemSection(json::object(), 42).seed, 42u);  // the document's seed
  EXPECT_EQ(io::readEcosystemSection({{"seed", 7}}, 42).seed, 7u);    // unless it gives its own
}

TEST(EcosystemSection, ReadsEveryKey) {
  const json s = section(json::parse(R"({
    "terrain": {"initial": "cone", "cells": [40, 30], "cell_size": 3, "height": 5, "floor": -20, "radius": 40},
    "water_level": 1.5, "iterations": 3, "iteration_time": 2.5, "spawns_per_type": 4,
    "currents": {"simulate": false, "prevailing": [0.2, -0.1], "venturi": 0.01,
                 "strokes": [{"points": [[-10, 0], [10, 0]], "speed": 0.7, "sigma": 6}]},
    "fitting": {"iterations": 50, "samples": 16}, "transport": {"tolerance": 0.001, "max_steps": 500},
    "objects": [{"type": "coral", "points": [[1, 2]]}, {"type": "reef", "points": [[0, 0], [5, 5]], "forced": false}],
    "events": [{"kind": "water_level", "start": 1, "end": 4, "amount": -2},
               {"kind": "subsidence", "start": 0, "end": 10, "amount": -1, "centre": [3, 4], "sigma": 9},
               {"kind": "storm", "start": 2, "end": 3, "centre": [0, 0], "sigma": 5, "wind": [1, 2]},
               {"kind": "temperature", "start": 5, "amount": 1.5}],
    "surface_temperature": 24, "temperature_lapse": 0.05, "seed": 9})"));
  const io::EcosystemSpec r = io::readEcosystemSection(s);
  EXPECT_EQ(r.definitionsSource, "inline");
  EXPECT_EQ(r.definitions.definitions.types.size(), 2u);
  EXPECT_EQ(r.terrain.nx, 40);
  EXPECT_EQ(r.terrain.ny, 30);
  EXPECT_EQ(r.terrain.cellSize, 3.0);
  EXPECT_EQ(r.terrain.height, 5.0);
  EXPECT_EQ(r.terrain.floor, -20.0);
  EXPECT_EQ(r.terrain.radius, 40.0);
  EXPECT_EQ(*r.waterLevel, 1.5);
  EXPECT_EQ(r.iterations, 3);
  EXPECT_EQ(r.settings.iterationTime, 2.5);
  EXPECT_EQ(r.settings.spawnsPerType, 4);
  EXPECT_FALSE(r.settings.simulateCurrents);
  EXPECT_EQ(r.settings.currentSimulation.prevailingWind.x, 0.2);
  EXPECT_EQ(r.settings.currentSimulation.prevailingWind.y, -0.1);
  EXPECT_EQ(r.settings.currentSimulation.venturi, 0.01);
  ASSERT_EQ(r.strokes.size(), 1u);
  EXPECT_EQ(r.strokes[0].speed, 0.7);
  EXPECT_EQ(r.strokes[0].sigma, 6.0);
  EXPECT_EQ(r.settings.fitting.iterations, 50);
  EXPECT_EQ(r.settings.fitting.samples, 16);
  EXPECT_EQ(r.settings.transport.tolerance, 0.001);
  EXPECT_EQ(r.settings.transport.maxSteps, 500);
  ASSERT_EQ(r.objects.size(), 2u);
  EXPECT_EQ(r.objects[0].typeIndex, r.definitions.typeIndex("coral"));
  EXPECT_EQ(r.objects[0].skeleton.kind, ecosystem::SkeletonKind::Point);
  EXPECT_TRUE(r.objects[0].forced);
  EXPECT_EQ(r.objects[1].skeleton.kind, ecosystem::SkeletonKind::Curve);
  EXPECT_FALSE(r.objects[1].forced);
  ASSERT_EQ(r.settings.events.size(), 4u);
  EXPECT_EQ(r.settings.events[0].kind, ecosystem::EventKind::WaterLevel);
  EXPECT_EQ(r.settings.events[0].end, 4.0);
  EXPECT_EQ(r.settings.events[1].kind, ecosystem::EventKind::Subsidence);
  EXPECT_EQ(r.settings.events[1].sigma, 9.0);
  EXPECT_EQ(r.settings.events[1].centre.y, 4.0);
  EXPECT_EQ(r.settings.events[2].kind, ecosystem::EventKind::Storm);
  EXPECT_EQ(r.settings.events[2].wind.y, 2.0);
  EXPECT_EQ(r.settings.events[3].kind, ecosystem::EventKind::Temperature);
  EXPECT_EQ(r.settings.events[3].end, 5.0);  // no end: a sudden change at its start
  EXPECT_EQ(r.settings.surfaceTemperature, 24.0);
  EXPECT_EQ(r.settings.temperatureLapse, 0.05);
  EXPECT_EQ(r.seed, 9u);

  // The resolved section reads back as the same spec.
  const json resolved = io::ecosystemSectionJson(r, 1.5);
  const io::EcosystemSpec again = io::readEcosystemSection(resolved);
  EXPECT_EQ(io::ecosystemSectionJson(again, 1.5), resolved);
  EXPECT_EQ(again.definitions.definitions, r.definitions.definitions);
}

TEST(EcosystemSection, ErrorsNameTheirJsonPath) {
  auto starts = [](const std::string& message, const std::string& prefix) { return message.rfind(prefix, 0) == 0; };
  EXPECT_TRUE(starts(refusal(section({{"iteratoins", 3}})), "ecosystem.iteratoins: unknown key"))
      << refusal(section({{"iteratoins", 3}}));
  EXPECT_TRUE(starts(refusal(section({{"iterations", 1000000}})), "ecosystem.iterations: must be in [0, 10000]"));
  EXPECT_TRUE(starts(refusal(section({{"iteration_time", 0}})), "ecosystem.iteration_time:"));
  EXPECT_TRUE(starts(refusal(section({{"definitions", 3}})), "ecosystem.definitions: must be \"default\""));
  json badFitness = definitions();
  badFitness["types"]["coral"]["fitness"] = "gauss(depth, 10, ";
  EXPECT_TRUE(starts(refusal(section({{"definitions", badFitness}})), "ecosystem.definitions.types.coral.fitness: column"))
      << refusal(section({{"definitions", badFitness}}));
  json badDecay = definitions();
  badDecay["materials"]["sand"]["decay"] = -1;
  EXPECT_TRUE(starts(refusal(section({{"definitions", badDecay}})), "ecosystem.definitions.materials.sand.decay:"));
  EXPECT_TRUE(
      starts(refusal(section({{"terrain", {{"initial", "volcano"}}}})), "ecosystem.terrain.initial: 'volcano' is not one of"));
  EXPECT_TRUE(starts(refusal(section({{"terrain", {{"initial", "island"}, {"cells", {4, 4}}}}})),
                     "ecosystem.terrain.cells: unknown key"));
  EXPECT_TRUE(starts(refusal(section({{"terrain", {{"initial", "cone"}, {"cells", {4, 1}}}}})),
                     "ecosystem.terrain.cells[1]: must be in [2,"));
  EXPECT_TRUE(starts(refusal(section({{"terrain", {{"initial", "cone"}, {"height", -40}}}})),
                     "ecosystem.terrain.height: must be above the floor"));
  EXPECT_TRUE(starts(refusal(section({{"currents", {{"strokes", {{{"points", {{0, 0}}}}}}}}})),
                     "ecosystem.currents.strokes[0].points: needs at least two"));
  EXPECT_TRUE(starts(refusal(section({{"currents", {{"venturi", -1}}}})), "ecosystem.currents.venturi:"));
  EXPECT_TRUE(starts(refusal(section({{"fitting", {{"samples", 2}}}})), "ecosystem.fitting.samples: must be in [4, 4096]"));
  EXPECT_TRUE(starts(refusal(section({{"transport", {{"max_steps", 0}}}})), "ecosystem.transport.max_steps:"));
  EXPECT_TRUE(starts(refusal(section({{"objects", {{{"type", "palm"}, {"points", {{0, 0}}}}}}})),
                     "ecosystem.objects[0].type: 'palm' is not a type of the definitions (known: coral, reef)"));
  EXPECT_TRUE(starts(refusal(section({{"objects", {{{"type", "coral"}, {"points", {{0, 0}, {1, 1}}}}}}})),
                     "ecosystem.objects[0].points: 'coral' has a point skeleton"));
  EXPECT_TRUE(starts(
      refusal(section({{"events", json::parse(R"([{"kind": "storm", "sigma": 1}, {"kind": "subsidence", "amount": 1}])")}})),
      "ecosystem.events[1].sigma: is missing"));
  EXPECT_TRUE(
      starts(refusal(section({{"events", json::parse(R"([{"kind": "storm", "sigma": -1}])")}})), "ecosystem.events[0].sigma:"));
  EXPECT_TRUE(starts(refusal(section({{"events", json::parse(R"([{"kind": "quake"}])")}})), "ecosystem.events[0].kind: 'quake'"));
  EXPECT_TRUE(starts(refusal(section({{"events", json::parse(R"([{"kind": "water_level", "start": 5, "end": 1}])")}})),
                     "ecosystem.events[0].end: must not come before the start"));
  EXPECT_TRUE(starts(refusal(section({{"events", json::parse(R"([{"kind": "water_level", "sigma": 2}])")}})),
                     "ecosystem.events[0].sigma: unknown key"));
  EXPECT_TRUE(starts(refusal(section({{"seed", -1}})), "ecosystem.seed: must be a non-negative integer"));
  try {
    io::readEcosystemSection(section({{"definitions", "/nonexistent/defs.json"}}));
    FAIL() << "a missing definitions file was accepted";
  } catch (const IoError& e) {
    EXPECT_TRUE(starts(e.what(), "ecosystem.definitions: cannot read")) << e.what();
  }
}

TEST(EcosystemSection, SyntheticTerrainsHaveTheirClosedForms) {
  io::EcosystemTerrainSpec cone;
  cone.source = io::EcosystemTerrainSource::Cone;
  cone.nx = cone.ny = 101;
  cone.cellSize = 2.0;
  cone.height = 10.0;
  cone.floor = -30.0;
  cone.radius = 80.0;
  const Grid<float> h = io::syntheticTerrain(cone);
  EXPECT_DOUBLE_EQ(h.geometry().position(50, 50).x, 0.0);  // centred on the origin
  EXPECT_FLOAT_EQ(h(50, 50), 10.0f);                       // the summit
  EXPECT_FLOAT_EQ(h(50 + 40, 50), -30.0f);                 // the rim, 80 m out
  EXPECT_FLOAT_EQ(h(0, 0), -30.0f);                        // the floor beyond
  EXPECT_FLOAT_EQ(h(50 + 20, 50), -10.0f);                 // halfway: (10 - 30) / 2
  io::EcosystemTerrainSpec canyon = cone;
  canyon.source = io::EcosystemTerrainSource::Canyon;
  canyon.height = -5.0;
  canyon.width = 60.0;
  const Grid<float> c = io::syntheticTerrain(canyon);
  EXPECT_FLOAT_EQ(c(0, 50), -30.0f);       // its axis, y = 0, whatever x
  EXPECT_FLOAT_EQ(c(77, 50 + 15), -5.0f);  // the rims, |y| = width / 2
  EXPECT_FLOAT_EQ(c(3, 50 - 30), -5.0f);
  EXPECT_FLOAT_EQ(c(10, 50 + 5), -30.0f + 25.0f * 10.0f / 30.0f);
  io::EcosystemTerrainSpec flat = cone;
  flat.source = io::EcosystemTerrainSource::Flat;
  flat.height = -7.0;
  EXPECT_FLOAT_EQ(io::syntheticTerrain(flat)(12, 34), -7.0f);
}

TEST(EcosystemSection, CurrentStrokesAreSampledOnTheGrid) {
  GridGeometry g{41, 41, {-40.0, -40.0}, {2.0, 2.0}};
  const Grid<Vec2> w = io::userCurrents({{{{-40.0, 0.0}, {40.0, 0.0}}, 1.5, 6.0}}, g);
  ASSERT_EQ(w.size(), g.count());
  EXPECT_NEAR(w(20, 20).x, 1.5, 0.02);  // on the stroke, along it
  EXPECT_NEAR(w(20, 20).y, 0.0, 0.02);
  EXPECT_NEAR(w(20, 40).x, 0.0, 1e-3);  // 40 m away: nothing
  EXPECT_EQ(io::userCurrents({}, g).size(), 0u);
}

TEST(EcosystemSection, ACoralSettlesWhereItsDepthIs) {
  const json scene = {{"ecosystem", section(json::parse(R"({"terrain": {"initial": "cone", "cells": [61, 61], "cell_size": 2,
                                               "height": 10, "floor": -30, "radius": 50},
                                               "iterations": 2, "spawns_per_type": 3, "currents": {"simulate": false},
                                               "objects": [{"type": "reef", "points": [[-20, -40], [20, -40]]}]})"))}};
  const io::EcosystemOutcome o = pipeline::runEcosystemScene(scene.dump());
  ASSERT_EQ(o.reports.size(), 2u);
  int corals = 0;
  for (const auto& obj : o.objects) {
    if (o.definitions.types[static_cast<std::size_t>(obj.type)].name != "coral") continue;
    ++corals;
    // depth 10 m where 10 - 40 r / 50 = -10: r = 25 m
    const double r = std::hypot(obj.skeleton.points[0].x, obj.skeleton.points[0].y);
    EXPECT_NEAR(r, 25.0, 4.0);
  }
  EXPECT_GT(corals, 0);
  EXPECT_EQ(o.objects.front().forced, true);  // the reef the artist placed
  EXPECT_EQ(o.environment.materials.size(), 1u);
  EXPECT_NE(o.sceneJson.find("\"water_level\": 0.0"), std::string::npos);
}

TEST(EcosystemSection, TheSceneRunsAndChecksItAfterTheIsland) {
  const io::SceneDocument noIsland = io::parseDocument(R"({"ecosystem": {"terrain": {"initial": "island"}}})");
  try {
    pipeline::checkScene(noIsland);
    FAIL() << "an ecosystem on a missing island was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "ecosystem.terrain.initial");
  }
  const io::SceneDocument eroded = io::parseDocument(R"({"ecosystem": {"terrain": {"initial": "eroded"}}})");
  EXPECT_THROW(pipeline::checkScene(eroded), InputError);
  const std::vector<std::string> lines =
      pipeline::checkScene(io::parseDocument(json({{"ecosystem", section({{"iterations", 1}})}}).dump()));
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0], "ecosystem (2 object types, 1 materials, cone terrain 128x128, 1 iterations)");
}

}  // namespace
