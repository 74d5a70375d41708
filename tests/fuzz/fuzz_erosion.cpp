/// @file fuzz_erosion.cpp
/// @brief libFuzzer target: whole erosion runs (pipeline::runErosionScene), capped to little
/// work. The scene is resolved first (resolveErosionScene: preset + overrides, validated); the
/// caps are then written into the input's erosion section as overrides, from the resolved
/// values: at most 20 particles, 2 iterations, 20 ground contacts each, 48 terrain cells per axis, Stable Fluids of at
/// most 16 cells per axis and 4 steps, an island of at most 48 x 48 samples. Terrains of kind
/// "mesh" with a "mesh" path and flows of kind "vdb" are left: they read files and fail cleanly
/// when the path does not exist.
#include <algorithm>
#include <nlohmann/json.hpp>

#include "FuzzCommon.h"
#include "atoll/io/SceneFile.h"
#include "atoll/island/IslandGenerator.h"
#include "atoll/pipeline/SceneRun.h"

namespace {

using json = nlohmann::json;

constexpr long kMaxParticles = 20, kMaxIterations = 2, kMaxTerrainCells = 48, kMaxFluidCells = 16, kMaxFluidSteps = 4,
               kMaxSteps = 1000, kMaxBounces = 20, kMaxTrajectories = 2, kMaxIslandSamples = 48;

long capped(const json& j, const char* key, long fallback, long cap) {
  const auto it = j.find(key);
  const long v = (it != j.end() && it->is_number_integer()) ? it->get<long>() : fallback;
  return std::min(v, cap);
}

json cappedCells(const json& cells, std::initializer_list<long> fallback, long cap) {
  json out = json::array();
  if (cells.is_array()) {
    for (const json& c : cells) out.push_back(c.is_number_integer() ? std::min(c.get<long>(), cap) : cap);
  } else {
    for (long c : fallback) out.push_back(std::min(c, cap));
  }
  return out;
}

/// The input scene with the caps above written into its erosion (and island) sections.
std::string cappedScene(const json& input, const json& resolved) {
  json scene = input;
  json& e = scene["erosion"];
  const json params = resolved.value("erosion", json::object());
  e["particles"] = capped(params, "particles", kMaxParticles, kMaxParticles);
  e["iterations"] = capped(params, "iterations", kMaxIterations, kMaxIterations);
  e["max_steps"] = capped(params, "max_steps", kMaxSteps, kMaxSteps);
  // A particle's ball can cover the whole capped terrain (a 5 m radius on 0.2 m voxels): its
  // contacts then cost the terrain's voxels each, so their number is capped too.
  e["max_bounces"] = capped(params, "max_bounces", kMaxBounces, kMaxBounces);
  e["record_trajectories"] = capped(params, "record_trajectories", 0, kMaxTrajectories);

  const json terrain = resolved.value("terrain", json::object());
  const bool meshFile = terrain.value("representation", "") == "mesh" && terrain.contains("mesh");
  if (!meshFile) e["terrain"]["cells"] = cappedCells(terrain.value("cells", json()), {100, 100}, kMaxTerrainCells);

  const json flow = resolved.value("flow", json::object());
  for (const char* medium : {"air", "water"}) {
    const json f = flow.value(medium, json::object());
    if (!f.is_object() || f.value("kind", "") != "stable_fluids") continue;
    json g = f;
    g["cells"] = cappedCells(f.value("cells", json()), {32, 32, 8}, kMaxFluidCells);
    g["steps"] = capped(f, "steps", kMaxFluidSteps, kMaxFluidSteps);
    e["flow"][medium] = g;
  }

  if (terrain.value("initial", "") == "island" && scene.contains("island") && scene["island"].is_object()) {
    json islandOnly = {{"island", scene["island"]}};
    Atoll::GridGeometry g{};
    try {
      g = Atoll::island::islandGrid(Atoll::io::parseScene(islandOnly.dump()).island);
    } catch (const std::exception&) {
      g.nx = g.ny = kMaxIslandSamples;  // refused anyway; keep the grid small in case
    }
    json& grid = scene["island"]["grid"];
    if (!grid.is_object()) grid = json::object();
    grid["resolution"] = {std::min<long>(g.nx, kMaxIslandSamples), std::min<long>(g.ny, kMaxIslandSamples)};
  }
  return scene.dump();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string text = AtollFuzz::text(data, size);
  std::string resolvedText;
  try {
    resolvedText = Atoll::pipeline::resolveErosionScene(text);
  } catch (const std::exception&) {
    return 0;  // refused: nothing to run (fuzz_scene covers the refusal itself)
  }
  AtollFuzz::refusing([&] {
    const json input = json::parse(text);
    const json resolved = json::parse(resolvedText);
    if (!input.is_object() || !resolved.is_object()) return;
    (void)Atoll::pipeline::runErosionScene(cappedScene(input, resolved));
  });
  return 0;
}
