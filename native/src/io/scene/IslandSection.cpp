#include "atoll/io/scene/IslandSection.h"

#include <array>
#include <string>

#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"

namespace Atoll::io {
namespace {

using island::IslandSketch;
using nlohmann::json;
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
    if (!region->is_string())
      throw InputError(rp + ".region", "must be one of island, beach, lagoon, reef, abyss, got " + shown(*region));
    const auto k = island::ringIndex(region->get<std::string>());
    if (!k)
      throw InputError(rp + ".region",
                       "'" + region->get<std::string>() + "' is not a ring (use island, beach, lagoon, reef or abyss)");
    if (seen[static_cast<std::size_t>(*k)])
      throw InputError(rp + ".region", "ring '" + region->get<std::string>() + "' is given twice");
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

IslandSketch readIslandSection(const json& section) {
  IslandSketch s;
  parseIsland(section, s);
  return s;
}

json islandSectionJson(const IslandSketch& s) {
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
  return {
      {"center", optionalPoint(s.center)},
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
       {{"resolution", {s.grid.nx, s.grid.ny}}, {"size", optionalPoint(s.grid.size)}, {"center", optionalPoint(s.grid.center)}}}};
}

}  // namespace Atoll::io
