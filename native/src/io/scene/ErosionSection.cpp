#include "atoll/io/scene/ErosionSection.h"

#include <memory>

#include "atoll/core/Error.h"
#include "atoll/flow/GridFlow.h"
#include "atoll/flow/SumFlow.h"
#include "atoll/io/ErosionParamsJson.h"
#include "atoll/io/JsonFields.h"
#include "atoll/io/Presets.h"
#include "erosion/Readers.h"

namespace Atoll::io {
namespace {

using namespace erosion;
using namespace erosion_section;
using namespace json_fields;

// A sub-object whose "kind" changed is replaced, not merged: its old keys belong to the old kind.
void replaceIfKindChanged(json& target, const json& patch) {
  if (patch.is_object() && patch.contains("kind") && target.is_object() && target.value("kind", "") != patch["kind"])
    target = json::object();
}

// The preset with the section's overrides applied (RFC 7386 merge patch).
json resolve(const json& s, std::optional<std::uint64_t> documentSeed) {
  const std::string p = "erosion";
  if (!s.is_object()) throw InputError(p, "must be an object, got " + shown(s));
  for (const char* k : {"terrain", "emitter", "flow"})
    if (s.contains(k) && !s[k].is_object()) throw InputError(p + "." + k, "must be an object, got " + shown(s[k]));
  if (s.contains("flow"))
    for (const char* medium : {"air", "water"})
      if (s["flow"].contains(medium) && !s["flow"][medium].is_object() && !s["flow"][medium].is_null())
        throw InputError(p + ".flow." + medium, "must be an object or null, got " + shown(s["flow"][medium]));
  allowKeys(s, p, {"preset",      "terrain",    "emitter",           "flow",     "particle",
                   "air",         "water",      "water_level",       "gravity",  "particles",
                   "iterations",  "time_step",  "contact_time",      "lifetime", "max_steps",
                   "max_bounces", "rest_speed", "deposit_on_settle", "seed",     "record_trajectories"});
  const std::string name = s.contains("preset") ? text(s["preset"], p + ".preset") : "rain";
  json merged = json::parse(erosionPresetJson(name));
  json params = json::object();
  for (const auto& [k, v] : s.items())
    if (k != "preset" && k != "terrain" && k != "emitter" && k != "flow") params[k] = v;
  if (s.contains("emitter")) replaceIfKindChanged(merged["emitter"], s["emitter"]);
  if (s.contains("flow") && s["flow"].is_object())
    for (const char* medium : {"air", "water"})
      if (s["flow"].contains(medium)) replaceIfKindChanged(merged["flow"][medium], s["flow"][medium]);
  json patch = {{"erosion", params}};
  for (const char* k : {"terrain", "emitter", "flow"})
    if (s.contains(k)) patch[k] = s[k];
  merged.merge_patch(patch);
  if (s.contains("flow")) allowKeys(s["flow"], p + ".flow", {"air", "water"});
  // The document's seed is the section's unless it gives its own (scene version 2).
  if (documentSeed && !(s.contains("seed") && !s["seed"].is_null())) merged["erosion"]["seed"] = *documentSeed;
  return merged;
}

// The currents [m/s] of a grid seen from the top as a flow, the same at every height.
std::shared_ptr<const FlowField> topViewFlow(const Grid<Vec2>& currents) {
  const GridGeometry& g = currents.geometry();
  if (g.nx < 1 || g.ny < 1 || currents.size() != g.count() || g.cellSize.x != g.cellSize.y)
    throw InputError("erosion.flow.water", "the currents given to the water must lie on a grid of square cells");
  Grid3Geometry v;
  v.nx = g.nx;
  v.ny = g.ny;
  v.nz = 1;
  v.origin = Vec3(g.origin.x, g.origin.y, 0.0);
  v.voxelSize = g.cellSize.x;
  Grid3<Vec3> velocities(v);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) velocities(i, j, 0) = Vec3(currents(i, j).x, currents(i, j).y, 0.0);
  }
  return std::make_shared<flow::GridFlow>(std::move(velocities), flow::OutsideGrid::Clamp);
}

// `own` plus `added` (either may be null).
std::unique_ptr<FlowField> withCurrents(std::unique_ptr<FlowField> own, const std::shared_ptr<const FlowField>& added) {
  if (!added) return own;
  std::vector<std::shared_ptr<const FlowField>> terms{added};
  if (own) terms.emplace_back(std::move(own));
  return std::make_unique<flow::SumFlow>(std::move(terms));
}

}  // namespace

json resolveErosionSection(const json& section, std::optional<std::uint64_t> documentSeed) {
  return guardedErosion([&] {
    json merged = resolve(section, documentSeed);
    ErosionParams params;
    readErosionParams(merged["erosion"], "erosion", params);
    validateErosionParams(params);
    return merged;
  });
}

std::optional<std::string> erosionInput(const json& resolved) {
  const json& t = resolved.contains("terrain") && resolved["terrain"].is_object() ? resolved["terrain"] : json::object();
  const bool islandHeights = t.contains("initial") && t["initial"] == "island";
  const bool ownMesh = t.value("representation", json("height_field")) == "mesh" && t.contains("mesh");
  if (islandHeights && !ownMesh) return std::string("island");
  return std::nullopt;
}

ErosionSetup buildErosionSetup(const json& merged, const ErosionLinks& links, ErosionOutcome& out) {
  return guardedErosion([&] {
    ErosionSetup setup;
    readErosionParams(merged["erosion"], "erosion", setup.params);
    validateErosionParams(setup.params);
    const ErosionParams& params = setup.params;
    out.preset = merged.value("name", "");
    out.conservesMatter = merged.value("conserves_matter", true);
    out.sceneJson = merged.dump(2);
    auto b = std::make_shared<Built>(
        buildTerrain(merged.value("terrain", json::object()), links.heights, links.mesh, params.seed, params.waterLevel));
    b->view = b->ground.get();
    out.representation = b->representation;
    if (links.hardness) {
      if (!b->heightField)
        throw InputError("erosion.terrain.representation",
                         "is '" + b->representation + "': a hardness from the ecosystem's materials needs 'height_field'");
      b->heightField->setHardness(*links.hardness);
    }
    checkContactWork(params, *b);
    setup.voxels = b->voxels;
    setup.emitter = buildEmitter(merged.value("emitter", json::object()), *b->view, params.waterLevel);
    const json flow = merged.value("flow", json::object());
    const double waterLevel = params.waterLevel;
    for (auto [medium, name] : {std::pair{&setup.air, "air"}, std::pair{&setup.water, "water"}}) {
      json spec = flow.value(name, json());
      const std::string path = std::string("erosion.flow.") + name;
      medium->refreshEvery = refreshInterval(spec, path);
      const std::shared_ptr<const FlowField> added =
          medium == &setup.water && links.waterCurrents ? topViewFlow(*links.waterCurrents) : nullptr;
      medium->flow = withCurrents(buildFlow(spec, path, *b, waterLevel), added);
      // Rebuilt from the terrain as it is then; `b` shares the setup's lifetime and its view
      // points at the terrain the setup owns.
      medium->rebuild = [b, spec, path, waterLevel, added] { return withCurrents(buildFlow(spec, path, *b, waterLevel), added); };
    }
    setup.ground = std::move(b->ground);
    return setup;
  });
}

}  // namespace Atoll::io
