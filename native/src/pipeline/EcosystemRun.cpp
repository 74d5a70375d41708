#include "atoll/pipeline/EcosystemRun.h"

#include <cstdio>
#include <optional>

#include "atoll/core/Error.h"
#include "atoll/ecosystem/ErosionCoupling.h"
#include "atoll/io/JsonFields.h"
#include "atoll/io/scene/EcosystemSection.h"
#include "atoll/io/scene/ErosionSection.h"
#include "atoll/io/scene/IslandSection.h"
#include "atoll/pipeline/SceneRun.h"

namespace Atoll::pipeline {
namespace {

using io::json_fields::json;
using Source = io::EcosystemTerrainSource;

const std::string kInitial = "ecosystem.terrain.initial";

// The sections a terrain taken from another section needs.
void requireInputs(const io::SceneDocument& doc, const io::EcosystemSpec& spec) {
  if (spec.terrain.source == Source::Island && !doc.has("island"))
    throw InputError(kInitial, "is 'island' but the scene has no island section");
  if (spec.terrain.source == Source::Eroded) {
    if (!doc.has("erosion")) throw InputError(kInitial, "is 'eroded' but the scene has no erosion section");
    const json resolved = io::resolveErosionSection(doc.section("erosion"), doc.seed);
    const std::string r = resolved.value("terrain", json::object()).value("representation", std::string("height_field"));
    if (r != "height_field" && r != "layered")
      throw InputError(
          kInitial, "is 'eroded' but the erosion's terrain is '" + r + "', which gives no heights (use height_field or layered)");
  }
}

// The scene's document as JSON text, for the runs that take it.
std::string documentText(const io::SceneDocument& doc) {
  json text = doc.sections;
  text["version"] = io::kSceneVersion;
  if (doc.seed) text["seed"] = *doc.seed;
  return text.dump();
}

// The erosion's water level [m] as its resolved section gives it.
std::optional<double> erosionWaterLevel(const erosion::ErosionOutcome& o) {
  const json j = json::parse(o.sceneJson, nullptr, false);
  if (j.is_object() && j.contains("erosion") && j["erosion"].contains("water_level") && j["erosion"]["water_level"].is_number())
    return j["erosion"]["water_level"].get<double>();
  return std::nullopt;
}

// The sediment lying on the ground after an erosion pass [m]: what the passes deposited less
// what they took back, never below 0.
void addSediment(Grid<float>& sediment, const erosion::ErosionOutcome& pass) {
  if (!pass.deposition) return;
  for (std::size_t k = 0; k < sediment.size() && k < pass.deposition->size(); ++k) {
    const float taken = pass.erosion && k < pass.erosion->size() ? pass.erosion->values()[k] : 0.0f;
    sediment.values()[k] = std::max(0.0f, sediment.values()[k] + pass.deposition->values()[k] - taken);
  }
}

// Feeds the sediment lying on the ground to the coupling's material (ErosionCoupling.h).
void supplySediment(ecosystem::Ecosystem& eco, const io::ErosionCouplingSpec& c, const Grid<float>& sediment) {
  if (c.sedimentIndex >= 0) eco.setGroundSource(c.sedimentIndex, ecosystem::sedimentSupply(sediment, c.sedimentRate));
}

// One erosion pass between two rounds: the scene's erosion section on the ecosystem's terrain H0,
// with the hardness of its materials and its currents as the coupling asks; the eroded heights
// become the ecosystem's terrain and the sediment they hold feeds its material.
io::ErosionPassOutcome erosionPass(const io::SceneDocument& doc, const io::ErosionCouplingSpec& c, ecosystem::Ecosystem& eco,
                                   Grid<float>& sediment, JobControl* job) {
  io::ErosionPassOutcome pass;
  if (c.hardness) pass.hardness = ecosystem::groundHardness(eco.environment(), eco.definitions().definitions, c.cover);
  const Grid<Vec2>* currents = c.currents ? &eco.environment().currents : nullptr;
  erosion::ErosionOutcome e = runCoupledErosion(doc, eco.initialHeights(), c.hardness ? &pass.hardness : nullptr, currents, job);
  if (!e.height || e.height->geometry().count() != eco.initialHeights().geometry().count())
    throw InputError(kInitial, "is 'eroded' but an erosion pass between rounds gave no heights on the ecosystem's grid");
  Grid<float> eroded(eco.initialHeights().geometry());
  std::copy(e.height->values().begin(), e.height->values().end(), eroded.values().begin());
  eco.setTerrain(std::move(eroded));
  addSediment(sediment, e);
  supplySediment(eco, c, sediment);
  pass.report = std::move(e.report);
  pass.report.trajectories.clear();
  if (e.erosion) pass.erosion = std::move(*e.erosion);
  if (e.deposition) pass.deposition = std::move(*e.deposition);
  return pass;
}

}  // namespace

io::EcosystemOutcome runEcosystem(const io::SceneDocument& doc, const EcosystemLinks& links, JobControl* job) {
  io::EcosystemSpec spec = io::readEcosystemSection(doc.section("ecosystem"), doc.seed);
  if (links.mask) spec.settings.mask = *links.mask;
  if (spec.erosion) requireInputs(doc, spec);  // the erosion passes between rounds run its erosion section
  Grid<float> heights;
  std::optional<double> waterLevel = spec.waterLevel;
  std::optional<erosion::ErosionOutcome> ownErosion;
  const erosion::ErosionOutcome* eroded = nullptr;  // the erosion run before the ecosystem, if any
  std::optional<island::IslandFields> island;
  const island::IslandFields* islandOf = links.island;
  auto generatedIsland = [&]() -> const island::IslandFields& {
    if (!islandOf) {
      island = island::generateIsland(io::readIslandSection(doc.section("island")));
      islandOf = &*island;
    }
    return *islandOf;
  };
  if (links.heights) {
    heights = *links.heights;
  } else if (spec.terrain.source == Source::Island) {
    requireInputs(doc, spec);
    heights = generatedIsland().height;
    if (!waterLevel) waterLevel = generatedIsland().waterLevel;
  } else if (spec.terrain.source == Source::Eroded) {
    requireInputs(doc, spec);
    const erosion::ErosionOutcome* e = links.erosion;
    if (!e) {
      ownErosion = runErosionScene(documentText(doc), nullptr, job);
      e = &*ownErosion;
    }
    eroded = e;
    if (!e->height)
      throw InputError(kInitial, "is 'eroded' but the erosion's '" + e->representation + "' terrain gives no heights");
    heights = *e->height;
    if (!waterLevel) waterLevel = erosionWaterLevel(*e);
  } else {
    heights = io::syntheticTerrain(spec.terrain);
  }
  const double level = waterLevel.value_or(0.0);
  ecosystem::Ecosystem eco = io::buildEcosystem(spec, std::move(heights), level);
  io::EcosystemOutcome out;
  out.definitions = spec.definitions.definitions;
  // Coupled with erosion: the sediment of the erosion run before the first round feeds the
  // ecosystem from the start, and an erosion pass runs between two rounds.
  Grid<float> sediment(eco.initialHeights().geometry(), 0.0f);
  if (spec.erosion && eroded) {
    addSediment(sediment, *eroded);
    supplySediment(eco, *spec.erosion, sediment);
  }
  const int rounds = spec.erosion ? spec.erosion->rounds : 1;
  const double steps = double(rounds) * double(spec.iterations) + double(rounds - 1);
  reportProgress(job, 0.0);
  int done = 0;
  for (int r = 0; r < rounds; ++r) {
    if (r > 0) {
      if (job && job->cancelled()) throw Cancelled();
      out.erosionPasses.push_back(erosionPass(doc, *spec.erosion, eco, sediment, nullptr));
      out.erosionPasses.back().afterIteration = static_cast<int>(out.reports.size());
      reportProgress(job, double(++done) / steps);
    }
    for (int k = 0; k < spec.iterations; ++k) {
      if (job && job->cancelled()) throw Cancelled();
      out.reports.push_back(eco.iterate(nullptr));
      reportProgress(job, double(++done) / steps);
    }
  }
  out.environment = eco.environment();
  out.objects = eco.objects();
  out.sceneJson = io::ecosystemSectionJson(spec, level).dump(2);
  return out;
}

io::EcosystemOutcome runEcosystemScene(const std::string& sceneJson, const Grid<float>* givenHeights, JobControl* job,
                                       const Grid<double>* mask) {
  const io::SceneDocument doc = io::parseDocument(sceneJson);
  EcosystemLinks links;
  links.heights = givenHeights;
  links.mask = mask;
  return runEcosystem(doc, links, job);
}

std::string checkEcosystem(const io::SceneDocument& doc) {
  const io::EcosystemSpec spec = io::readEcosystemSection(doc.section("ecosystem"), doc.seed);
  requireInputs(doc, spec);
  const ecosystem::Definitions& d = spec.definitions.definitions;
  char line[256];
  if (spec.erosion) {
    std::snprintf(
        line, sizeof line,
        "ecosystem (%zu object types, %zu materials, %s terrain, %d rounds of %d iterations, an erosion pass between two)",
        d.types.size(), d.materials.size(), io::terrainSourceName(spec.terrain.source), spec.erosion->rounds, spec.iterations);
  } else if (spec.terrain.source == Source::Island || spec.terrain.source == Source::Eroded) {
    std::snprintf(line, sizeof line, "ecosystem (%zu object types, %zu materials, %s terrain, %d iterations)", d.types.size(),
                  d.materials.size(), io::terrainSourceName(spec.terrain.source), spec.iterations);
  } else {
    std::snprintf(line, sizeof line, "ecosystem (%zu object types, %zu materials, %s terrain %dx%d, %d iterations)",
                  d.types.size(), d.materials.size(), io::terrainSourceName(spec.terrain.source), spec.terrain.nx,
                  spec.terrain.ny, spec.iterations);
  }
  return line;
}

}  // namespace Atoll::pipeline
