#include "atoll/pipeline/SceneRun.h"

#include <cmath>
#include <cstdio>

#include "atoll/core/Error.h"
#include "atoll/core/GridResample.h"
#include "atoll/io/JsonFields.h"
#include "atoll/io/scene/ErosionSection.h"
#include "atoll/io/scene/IslandSection.h"
#include "atoll/pipeline/EcosystemRun.h"

namespace Atoll::pipeline {
namespace {

using io::json_fields::json;

// The island of the document's island section.
island::IslandFields islandOf(const io::SceneDocument& doc, JobControl* job) {
  return island::generateIsland(io::readIslandSection(doc.section("island")), job);
}

// The erosion section of the document, resolved, and the terrain it erodes if another section
// gives it. `island`: the island already generated from the document, if any.
struct ErosionInputs {
  json resolved;
  std::optional<Grid<float>> heights;
};

// Heights that another section or the caller gives, on the spacing that the erosion section's
// own `terrain.cell_size` or `terrain.cells` asks for (the preset's values are for the preset's
// terrain, not this one), and the resolved section made to say what runs: its cells the grid's
// [nx, ny] (and nz where the section gave three), its cell_size the new spacing. Nothing when the
// section sets neither.
std::optional<Grid<float>> resampledAsAsked(const json& own, const Grid<float>& heights, json& resolved) {
  if (!own.is_object() || !own.contains("terrain") || !own["terrain"].is_object()) return std::nullopt;
  const json& t = own["terrain"];
  const bool cellsGiven = t.contains("cells") && t["cells"].is_array() && (t["cells"].size() == 2 || t["cells"].size() == 3);
  if (!t.contains("cell_size") && !cellsGiven) return std::nullopt;
  const GridGeometry& g = heights.geometry();
  const std::string field = "erosion.terrain.cell_size";
  double cell = 0.0;
  if (t.contains("cell_size")) {
    cell = io::json_fields::number(t["cell_size"], field);
  } else {
    const int nx = io::json_fields::integer(t["cells"][0], "erosion.terrain.cells[0]");
    const int ny = io::json_fields::integer(t["cells"][1], "erosion.terrain.cells[1]");
    cell = cellForSamples(nx, ny, {(g.nx - 1) * g.cellSize.x, (g.ny - 1) * g.cellSize.y}, "erosion.terrain.cells");
  }
  const bool same = g.cellSize.x == g.cellSize.y && std::abs(cell - g.cellSize.x) <= 1e-9 * g.cellSize.x;
  Grid<float> out = same ? heights : resampleGrid(heights, cell, field);
  json& terrain = resolved["terrain"];
  terrain["cell_size"] = out.geometry().cellSize.x;
  json cells = json::array({out.nx(), out.ny()});
  if (cellsGiven && t["cells"].size() == 3) cells.push_back(t["cells"][2]);
  terrain["cells"] = cells;
  return out;
}

ErosionInputs erosionInputs(const io::SceneDocument& doc, const Grid<float>* given, const island::IslandFields* island) {
  ErosionInputs in;
  const json& own = doc.section("erosion");
  in.resolved = io::resolveErosionSection(own, doc.seed);
  if (!given && io::erosionInput(in.resolved) == "island" && doc.has("island"))
    in.heights = island ? island->height : islandOf(doc, nullptr).height;
  const Grid<float>* source = given ? given : in.heights ? &*in.heights : nullptr;
  if (source) {
    if (auto resampled = resampledAsAsked(own, *source, in.resolved)) in.heights = std::move(resampled);
  }
  return in;
}

// What an erosion pass takes from the ecosystem it alternates with (runCoupledErosion).
struct FromEcosystem {
  const Grid<float>* hardness = nullptr;
  const Grid<Vec2>* currents = nullptr;
};

erosion::ErosionOutcome runErosion(const io::SceneDocument& doc, const Grid<float>* given, const TriangleMesh* mesh,
                                   const island::IslandFields* island, JobControl* job, bool runParticles,
                                   FromEcosystem ecosystem = {}) {
  ErosionInputs in = erosionInputs(doc, given, island);
  erosion::ErosionOutcome out;
  const Grid<float>* heights = in.heights ? &*in.heights : given;
  if (ecosystem.hardness && heights && ecosystem.hardness->geometry().count() != heights->geometry().count())
    throw InputError("erosion.terrain.cells",
                     "the erosion's grid differs from the ecosystem's, whose materials give its hardness");
  io::ErosionLinks links{heights, mesh, ecosystem.hardness, ecosystem.currents};
  erosion::ErosionSetup setup = io::buildErosionSetup(in.resolved, links, out);
  reportProgress(job, 0.02);
  if (runParticles) io::guardedErosion([&] { erosion::runErosion(setup, out, job); });
  return out;
}

}  // namespace

SceneResults runScene(const io::SceneDocument& doc, JobControl* job) {
  SceneResults r;
  const std::vector<std::string> sections = doc.present();
  if (sections.empty()) throw InputError("scene", "has no section to run (island, erosion or ecosystem)");
  for (const std::string& name : sections) {
    if (job && job->cancelled()) throw Cancelled();
    if (name == "island") r.island = islandOf(doc, job);
    if (name == "erosion") r.erosion = runErosion(doc, nullptr, nullptr, r.island ? &*r.island : nullptr, job, true);
    if (name == "ecosystem")
      r.ecosystem = runEcosystem(doc, {nullptr, r.island ? &*r.island : nullptr, r.erosion ? &*r.erosion : nullptr}, job);
    r.ran.push_back(name);
  }
  return r;
}

std::vector<std::string> checkScene(const io::SceneDocument& doc) {
  std::vector<std::string> lines;
  const std::vector<std::string> sections = doc.present();
  if (sections.empty()) throw InputError("scene", "has no section to check (island, erosion or ecosystem)");
  char line[256];
  for (const std::string& name : sections) {
    if (name == "island") {
      const GridGeometry g = island::islandGrid(io::readIslandSection(doc.section("island")));
      std::snprintf(line, sizeof line, "island (grid %dx%d, cell %.3g m)", g.nx, g.ny, g.cellSize.x);
    }
    if (name == "erosion") {
      const erosion::ErosionOutcome o = runErosion(doc, nullptr, nullptr, nullptr, nullptr, false);
      std::snprintf(line, sizeof line, "erosion section (preset '%s' on a %s terrain)", o.preset.c_str(),
                    o.representation.c_str());
    }
    if (name == "ecosystem") std::snprintf(line, sizeof line, "%s", checkEcosystem(doc).c_str());
    lines.emplace_back(line);
  }
  return lines;
}

erosion::ErosionOutcome runErosionScene(const std::string& sceneJson, const Grid<float>* givenHeight, JobControl* job,
                                        const TriangleMesh* givenMesh) {
  const io::SceneDocument doc = io::parseDocument(sceneJson);
  return runErosion(doc, givenHeight, givenMesh, nullptr, job, true);
}

erosion::ErosionOutcome runCoupledErosion(const io::SceneDocument& doc, const Grid<float>& heights, const Grid<float>* hardness,
                                          const Grid<Vec2>* waterCurrents, JobControl* job) {
  return runErosion(doc, &heights, nullptr, nullptr, job, true, {hardness, waterCurrents});
}

erosion::ErosionOutcome checkErosionScene(const std::string& sceneJson) {
  const io::SceneDocument doc = io::parseDocument(sceneJson);
  return runErosion(doc, nullptr, nullptr, nullptr, nullptr, false);
}

std::string resolveErosionScene(const std::string& sceneJson) {
  const io::SceneDocument doc = io::parseDocument(sceneJson);
  return io::resolveErosionSection(doc.section("erosion"), doc.seed).dump(2);
}

}  // namespace Atoll::pipeline
