#include "atoll/io/SceneFile.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"
#include "atoll/io/scene/Document.h"
#include "atoll/io/scene/IslandSection.h"

namespace Atoll::io {

using island::IslandSketch;
using nlohmann::json;

Scene sceneOf(const SceneDocument& doc) {
  Scene scene;
  scene.seed = doc.seed.value_or(0);
  scene.island = readIslandSection(doc.section("island"));
  return scene;
}

Scene parseScene(const std::string& text) {
  try {
    return sceneOf(parseDocument(text));
  } catch (const json::exception& e) {  // a value of a kind the reader did not expect
    throw InputError("island", "has a value of the wrong kind: " + json_fields::plainMessage(e.what()));
  }
}

Scene loadScene(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError("cannot read scene file '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return parseScene(ss.str());
}

std::string sceneToJson(const Scene& scene, int indent) {
  const json out = {
      {"schema", "atoll.scene"}, {"version", kSceneVersion}, {"seed", scene.seed}, {"island", islandSectionJson(scene.island)}};
  return out.dump(indent);
}

std::string normalizedDocument(const SceneDocument& doc, int indent) {
  json out = {{"schema", "atoll.scene"}, {"version", kSceneVersion}, {"seed", doc.seed.value_or(0)}};
  for (const std::string& name : doc.present())
    out[name] = name == "island" ? islandSectionJson(readIslandSection(doc.section(name))) : doc.section(name);
  return out.dump(indent);
}

Scene defaultScene() {
  Scene scene;
  IslandSketch& s = scene.island;
  // Rings drawn by hand around (0, 0): a shared lobed outline (the island's shape echoed by its
  // reef), a little wobble of each stroke's own, and unevenly spaced points.
  const double radii[island::kRingCount] = {420.0, 520.0, 1050.0, 1250.0, 1900.0};
  const double lobes[island::kRingCount] = {0.16, 0.15, 0.10, 0.09, 0.05};
  for (int k = 0; k < island::kRingCount; ++k) {
    auto& ring = s.rings[static_cast<std::size_t>(k)];
    const int n = 48 + 8 * k;
    for (int i = 0; i < n; ++i) {
      const double u = (i + 0.3 * std::sin(1.7 * i)) / n;
      const double t = 2.0 * std::numbers::pi * u;
      const double shape = 0.6 * std::sin(2.0 * t + 0.4) + 0.4 * std::cos(3.0 * t + 1.3);
      const double r = radii[k] * (1.0 + lobes[k] * shape + 0.03 * std::sin(5.0 * t + k));
      ring.points.push_back({1.1 * r * std::cos(t), 0.92 * r * std::sin(t)});
    }
    ring.closed = true;
  }
  // Front-view profile from the centre outwards (s, z), landmarks near the mean ring radii.
  s.profile = {{0, 310},   {120, 270},  {260, 170},   {380, 40},    {430, 6},     {480, 1.5},
               {530, -1},  {640, -4},   {800, -6},    {980, -5},    {1080, -3},   {1180, -1.5},
               {1260, -4}, {1400, -40}, {1600, -160}, {1900, -420}, {2300, -700}, {2700, -800}};
  // Trade wind bending the southern reef eastwards, and a gust pushing the north-east reef south.
  s.wind.push_back({{{-1700, -1100}, {-800, -560}, {0, -470}, {800, -600}, {1700, -1150}}, 240.0, 180.0});
  s.wind.push_back({{{600, 1700}, {1000, 1000}, {1250, 300}}, 240.0, 180.0});
  s.grid.nx = s.grid.ny = 512;
  return scene;
}

}  // namespace Atoll::io
