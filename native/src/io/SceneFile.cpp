#include "atoll/io/SceneFile.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"
#include "atoll/io/JsonFields.h"

namespace Atoll::io {
namespace {

using nlohmann::json;
using island::IslandSketch;
using namespace json_fields;


void parseCoral(const json& j, island::CoralParams& c) {
  const std::string p = "island.coral";
  allowKeys(j, p, {"enabled", "lagoon_depth", "back_reef_depth", "crest_depth", "photic_depth", "crest_start", "smoothness"});
  ifPresent(j, "enabled", [&](const json& v) { c.enabled = boolean(v, p + ".enabled"); });
  ifPresent(j, "lagoon_depth", [&](const json& v) { c.lagoonDepth = number(v, p + ".lagoon_depth"); });
  ifPresent(j, "back_reef_depth", [&](const json& v) { c.backReefDepth = number(v, p + ".back_reef_depth"); });
  ifPresent(j, "crest_depth", [&](const json& v) { c.crestDepth = number(v, p + ".crest_depth"); });
  ifPresent(j, "photic_depth", [&](const json& v) { c.photicDepth = number(v, p + ".photic_depth"); });
  ifPresent(j, "crest_start", [&](const json& v) { c.crestStart = number(v, p + ".crest_start"); });
  ifPresent(j, "smoothness", [&](const json& v) { c.smoothness = number(v, p + ".smoothness"); });
}

void parseGrid(const json& j, island::GridSpec& g) {
  const std::string p = "island.grid";
  allowKeys(j, p, {"resolution", "size", "center"});
  ifPresent(j, "resolution", [&](const json& v) {
    if (v.is_number_integer()) {
      g.nx = g.ny = integer(v, p + ".resolution");
    } else {
      if (!v.is_array() || v.size() != 2) throw InputError(p + ".resolution", "must be an integer or [nx, ny], got " + shown(v));
      g.nx = integer(v[0], p + ".resolution[0]");
      g.ny = integer(v[1], p + ".resolution[1]");
      for (int k = 0; k < 2; ++k) {
        const int n = k == 0 ? g.nx : g.ny;
        if (n < 2 || n > limits::kMaxGridSide)
          throw InputError(p + ".resolution[" + std::to_string(k) + "]",
                           "must be in [2, " + std::to_string(limits::kMaxGridSide) + "], got " + std::to_string(n));
      }
    }
  });
  ifPresent(j, "size", [&](const json& v) {
    if (v.is_number()) {
      const double s = number(v, p + ".size");
      g.size = Vec2{s, s};
    } else {
      g.size = point(v, p + ".size");
    }
  });
  ifPresent(j, "center", [&](const json& v) { g.center = point(v, p + ".center"); });
}

void parseIsland(const json& j, IslandSketch& s) {
  const std::string p = "island";
  allowKeys(j, p, {"center", "rings", "profile", "wind", "resistance", "water_level", "subsidence", "coral", "grid"});
  ifPresent(j, "center", [&](const json& v) { s.center = point(v, p + ".center"); });

  auto rings = j.find("rings");
  if (rings == j.end() || rings->is_null()) throw InputError(p + ".rings", "is missing: the top-view sketch needs its rings");
  if (!rings->is_array()) throw InputError(p + ".rings", "must be a list of rings, got " + shown(*rings));
  std::array<bool, island::kRingCount> seen{};
  for (std::size_t i = 0; i < rings->size(); ++i) {
    const std::string rp = p + ".rings[" + std::to_string(i) + "]";
    const json& r = (*rings)[i];
    allowKeys(r, rp, {"region", "points", "closed"});
    auto region = r.find("region");
    if (region == r.end()) throw InputError(rp + ".region", "is missing (one of island, beach, lagoon, reef, abyss)");
    if (!region->is_string()) throw InputError(rp + ".region", "must be one of island, beach, lagoon, reef, abyss, got " + shown(*region));
    const auto k = island::ringIndex(region->get<std::string>());
    if (!k) throw InputError(rp + ".region", "'" + region->get<std::string>() + "' is not a ring (use island, beach, lagoon, reef or abyss)");
    if (seen[static_cast<std::size_t>(*k)]) throw InputError(rp + ".region", "ring '" + region->get<std::string>() + "' is given twice");
    seen[static_cast<std::size_t>(*k)] = true;
    auto pts = r.find("points");
    if (pts == r.end()) throw InputError(rp + ".points", "is missing");
    island::RingStroke& ring = s.rings[static_cast<std::size_t>(*k)];
    ring.points = points(*pts, rp + ".points");
    // Checked here with the list index the file uses (the sketch orders rings by region).
    for (std::size_t q = 0; q < ring.points.size(); ++q)
      limits::requirePoint(ring.points[q], rp + ".points[" + std::to_string(q) + "]");
    ifPresent(r, "closed", [&](const json& v) { ring.closed = boolean(v, rp + ".closed"); });
  }
  for (int k = 0; k < island::kRingCount; ++k)
    if (!seen[static_cast<std::size_t>(k)])
      throw InputError(p + ".rings", "ring '" + std::string(island::kRingNames[static_cast<std::size_t>(k)]) + "' is missing");

  auto profile = j.find("profile");
  if (profile == j.end() || profile->is_null()) throw InputError(p + ".profile", "is missing: the island needs a profile sketch");
  allowKeys(*profile, p + ".profile", {"points"});
  if (!profile->contains("points")) throw InputError(p + ".profile.points", "is missing");
  s.profile = points((*profile)["points"], p + ".profile.points");

  ifPresent(j, "wind", [&](const json& v) {
    if (!v.is_array()) throw InputError(p + ".wind", "must be a list of strokes, got " + shown(v));
    s.wind.clear();
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::string wp = p + ".wind[" + std::to_string(i) + "]";
      allowKeys(v[i], wp, {"points", "width", "strength"});
      island::WindStroke w;
      if (!v[i].contains("points")) throw InputError(wp + ".points", "is missing");
      w.points = points(v[i]["points"], wp + ".points");
      ifPresent(v[i], "width", [&](const json& x) { w.width = number(x, wp + ".width"); });
      ifPresent(v[i], "strength", [&](const json& x) { w.strength = number(x, wp + ".strength"); });
      s.wind.push_back(std::move(w));
    }
  });
  ifPresent(j, "resistance", [&](const json& v) {
    allowKeys(v, p + ".resistance", {"island", "beach", "lagoon", "reef", "fore_reef", "abyss"});
    for (std::size_t b = 0; b < island::kResistanceBands.size(); ++b) {
      const std::string key(island::kResistanceBands[b]);
      ifPresent(v, key.c_str(), [&](const json& x) { s.resistance[b] = number(x, p + ".resistance." + key); });
    }
  });
  ifPresent(j, "water_level", [&](const json& v) { s.waterLevel = number(v, p + ".water_level"); });
  ifPresent(j, "subsidence", [&](const json& v) { s.subsidence = number(v, p + ".subsidence"); });
  ifPresent(j, "coral", [&](const json& v) { parseCoral(v, s.coral); });
  ifPresent(j, "grid", [&](const json& v) { parseGrid(v, s.grid); });
}

json pointsJson(const std::vector<Vec2>& pts) {
  json a = json::array();
  for (const Vec2& q : pts) a.push_back({q.x, q.y});
  return a;
}

json optionalPoint(const std::optional<Vec2>& p) { return p ? json{p->x, p->y} : json(nullptr); }

}  // namespace

static Scene parseSceneUnguarded(const std::string& text) {
  const json j = parseJsonText(text);
  // Other engines' sections may sit beside the island's; each is read by its own reader.
  checkEnvelope(j, {"island", "erosion"}, kSceneVersion);
  Scene scene;
  ifPresent(j, "seed", [&](const json& v) {
    if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<long long>() >= 0))
      throw InputError("seed", "must be a non-negative integer, got " + shown(v));
    scene.seed = v.get<std::uint64_t>();
  });
  auto island = j.find("island");
  if (island == j.end()) throw InputError("island", "is missing");
  parseIsland(*island, scene.island);
  return scene;
}

Scene parseScene(const std::string& text) {
  try {
    return parseSceneUnguarded(text);
  } catch (const json::exception& e) {  // a value of a kind the reader did not expect
    const std::string m = plainMessage(e.what());
    throw InputError("island", "has a value of the wrong kind: " + m);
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
  const IslandSketch& s = scene.island;
  json rings = json::array();
  for (int k = 0; k < island::kRingCount; ++k)
    rings.push_back({{"region", std::string(island::kRingNames[static_cast<std::size_t>(k)])},
                     {"points", pointsJson(s.rings[static_cast<std::size_t>(k)].points)},
                     {"closed", s.rings[static_cast<std::size_t>(k)].closed}});
  json wind = json::array();
  for (const auto& w : s.wind) wind.push_back({{"points", pointsJson(w.points)}, {"width", w.width}, {"strength", w.strength}});
  json resistance = json::object();
  for (std::size_t b = 0; b < island::kResistanceBands.size(); ++b)
    resistance[std::string(island::kResistanceBands[b])] = s.resistance[b];
  const auto& c = s.coral;
  json out = {
      {"schema", "atoll.scene"},
      {"version", kSceneVersion},
      {"seed", scene.seed},
      {"island",
       {{"center", optionalPoint(s.center)},
        {"rings", rings},
        {"profile", {{"points", pointsJson(s.profile)}}},
        {"wind", wind},
        {"resistance", resistance},
        {"water_level", s.waterLevel},
        {"subsidence", s.subsidence},
        {"coral",
         {{"enabled", c.enabled},
          {"lagoon_depth", c.lagoonDepth},
          {"back_reef_depth", c.backReefDepth},
          {"crest_depth", c.crestDepth},
          {"photic_depth", c.photicDepth},
          {"crest_start", c.crestStart},
          {"smoothness", c.smoothness}}},
        {"grid",
         {{"resolution", {s.grid.nx, s.grid.ny}},
          {"size", optionalPoint(s.grid.size)},
          {"center", optionalPoint(s.grid.center)}}}}}};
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
  s.profile = {{0, 310},    {120, 270},  {260, 170},  {380, 40},   {430, 6},     {480, 1.5}, {530, -1},
               {640, -4},   {800, -6},   {980, -5},   {1080, -3},  {1180, -1.5}, {1260, -4}, {1400, -40},
               {1600, -160}, {1900, -420}, {2300, -700}, {2700, -800}};
  // Trade wind bending the southern reef eastwards, and a gust pushing the north-east reef south.
  s.wind.push_back({{{-1700, -1100}, {-800, -560}, {0, -470}, {800, -600}, {1700, -1150}}, 240.0, 180.0});
  s.wind.push_back({{{600, 1700}, {1000, 1000}, {1250, 300}}, 240.0, 180.0});
  s.grid.nx = s.grid.ny = 512;
  return scene;
}

}  // namespace Atoll::io
