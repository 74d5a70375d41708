#include "atoll/pipeline/EcosystemRun.h"

#include <cstdio>
#include <optional>

#include "atoll/core/Error.h"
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

}  // namespace

io::EcosystemOutcome runEcosystem(const io::SceneDocument& doc, const EcosystemLinks& links, JobControl* job) {
  const io::EcosystemSpec spec = io::readEcosystemSection(doc.section("ecosystem"), doc.seed);
  Grid<float> heights;
  std::optional<double> waterLevel = spec.waterLevel;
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
    std::optional<erosion::ErosionOutcome> eroded;
    const erosion::ErosionOutcome* e = links.erosion;
    if (!e) {
      eroded = runErosionScene(documentText(doc), nullptr, job);
      e = &*eroded;
    }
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
  reportProgress(job, 0.0);
  for (int k = 0; k < spec.iterations; ++k) {
    if (job && job->cancelled()) throw Cancelled();
    out.reports.push_back(eco.iterate(nullptr));
    reportProgress(job, double(k + 1) / double(spec.iterations));
  }
  out.environment = eco.environment();
  out.objects = eco.objects();
  out.sceneJson = io::ecosystemSectionJson(spec, level).dump(2);
  return out;
}

io::EcosystemOutcome runEcosystemScene(const std::string& sceneJson, const Grid<float>* givenHeights, JobControl* job) {
  const io::SceneDocument doc = io::parseDocument(sceneJson);
  EcosystemLinks links;
  links.heights = givenHeights;
  return runEcosystem(doc, links, job);
}

std::string checkEcosystem(const io::SceneDocument& doc) {
  const io::EcosystemSpec spec = io::readEcosystemSection(doc.section("ecosystem"), doc.seed);
  requireInputs(doc, spec);
  const ecosystem::Definitions& d = spec.definitions.definitions;
  char line[256];
  if (spec.terrain.source == Source::Island || spec.terrain.source == Source::Eroded) {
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
