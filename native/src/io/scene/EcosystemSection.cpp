#include "atoll/io/scene/EcosystemSection.h"

#include <cmath>

#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"
#include "atoll/io/EcosystemDefinitions.h"
#include "atoll/io/SceneFile.h"
#include "ecosystem/Readers.h"

namespace Atoll::io {
namespace ecosystem_section {

using namespace json_fields;

double numberIn(const json& v, const std::string& path, double lo, double hi) {
  const double x = number(v, path);
  limits::requireRange(x, lo, hi, path);
  return x;
}

int integerIn(const json& v, const std::string& path, int lo, int hi) {
  const int n = integer(v, path);
  if (n < lo || n > hi)
    throw InputError(path, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + std::to_string(n));
  return n;
}

std::uint64_t seedAt(const json& v, const std::string& path) {
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<long long>() >= 0))
    throw InputError(path, "must be a non-negative integer, got " + shown(v));
  return v.get<std::uint64_t>();
}

}  // namespace ecosystem_section

namespace {

using namespace json_fields;
using namespace ecosystem_section;
using ecosystem::SkeletonKind;

std::string typeNames(const ecosystem::Definitions& d) {
  std::string names;
  for (const auto& t : d.types) names += (names.empty() ? "" : ", ") + t.name;
  return names;
}

ForcedObjectSpec readObject(const json& o, const std::string& p, const ecosystem::CompiledDefinitions& defs) {
  object(o, p);
  allowKeys(o, p, {"type", "points", "forced", "age"});
  ForcedObjectSpec s;
  if (!o.contains("type")) throw InputError(p + ".type", "is missing: the name of an object type");
  s.type = text(o["type"], p + ".type");
  s.typeIndex = defs.typeIndex(s.type);
  if (s.typeIndex < 0)
    throw InputError(p + ".type",
                     "'" + s.type + "' is not a type of the definitions (known: " + typeNames(defs.definitions) + ")");
  const SkeletonKind kind = defs.definitions.types[static_cast<std::size_t>(s.typeIndex)].skeleton;
  s.skeleton.kind = kind;
  if (!o.contains("points")) throw InputError(p + ".points", "is missing: the object's skeleton [[x, y], ...] [m]");
  s.skeleton.points = points(o["points"], p + ".points");
  for (std::size_t k = 0; k < s.skeleton.points.size(); ++k)
    limits::requirePoint(s.skeleton.points[k], p + ".points[" + std::to_string(k) + "]");
  const std::size_t n = s.skeleton.points.size();
  const std::string what = "'" + s.type + "' has a " + ecosystem::skeletonName(kind) + " skeleton: ";
  if (kind == SkeletonKind::Point && n != 1) throw InputError(p + ".points", what + "one point, got " + std::to_string(n));
  if (kind == SkeletonKind::Curve && n < 2)
    throw InputError(p + ".points", what + "at least two points, got " + std::to_string(n));
  if (kind == SkeletonKind::Region && n < 3)
    throw InputError(p + ".points", what + "at least three points, got " + std::to_string(n));
  if (!ecosystem::isWellFormed(s.skeleton)) throw InputError(p + ".points", "has two consecutive points at the same place");
  if (kind == SkeletonKind::Region && ecosystem::selfIntersects(s.skeleton))
    throw InputError(p + ".points", "the region's outline crosses itself");
  ifPresent(o, "forced", [&](const json& v) { s.forced = boolean(v, p + ".forced"); });
  ifPresent(o, "age", [&](const json& v) { s.age = numberIn(v, p + ".age", 0.0, 1e15); });
  return s;
}

void readFitting(const json& f, ecosystem::FitSettings& fit) {
  const std::string p = kRoot + ".fitting";
  object(f, p);
  allowKeys(f, p, {"iterations", "samples"});
  ifPresent(f, "iterations",
            [&](const json& v) { fit.iterations = integerIn(v, p + ".iterations", 0, kMaxEcosystemFitIterations); });
  ifPresent(f, "samples", [&](const json& v) { fit.samples = integerIn(v, p + ".samples", 4, 4096); });
}

void readTransport(const json& t, ecosystem::TransportSettings& s) {
  const std::string p = kRoot + ".transport";
  object(t, p);
  allowKeys(t, p, {"tolerance", "max_steps"});
  ifPresent(t, "tolerance", [&](const json& v) {
    s.tolerance = numberIn(v, p + ".tolerance", 0.0, 1.0);
    if (!(s.tolerance > 0.0)) throw InputError(p + ".tolerance", "must be in ]0, 1], got 0");
  });
  ifPresent(t, "max_steps", [&](const json& v) { s.maxSteps = integerIn(v, p + ".max_steps", 1, kMaxEcosystemTransportSteps); });
}

}  // namespace

EcosystemSpec readEcosystemSection(const json& section, std::optional<std::uint64_t> documentSeed) {
  const std::string& p = kRoot;
  object(section, p);
  allowKeys(section, p,
            {"definitions", "terrain", "water_level", "iterations", "iteration_time", "spawns_per_type", "currents", "fitting",
             "transport", "objects", "events", "surface_temperature", "temperature_lapse", "start_time", "erosion", "seed"});
  EcosystemSpec s;
  s.seed = documentSeed.value_or(0);
  ifPresent(section, "seed", [&](const json& v) { s.seed = seedAt(v, p + ".seed"); });
  const json definitions =
      section.contains("definitions") && !section["definitions"].is_null() ? section["definitions"] : json("default");
  const ecosystem::Definitions defs = readDefinitionsAt(definitions, s.definitionsSource);
  s.definitions = within(p + ".definitions", [&] { return ecosystem::compileDefinitions(defs, s.seed); });
  s.terrain = readTerrain(section.contains("terrain") && !section["terrain"].is_null() ? section["terrain"] : json::object());
  ifPresent(section, "water_level", [&](const json& v) {
    s.waterLevel = number(v, p + ".water_level");
    limits::requireCoordinate(*s.waterLevel, p + ".water_level");
  });
  ifPresent(section, "iterations",
            [&](const json& v) { s.iterations = integerIn(v, p + ".iterations", 0, kMaxEcosystemIterations); });
  ecosystem::EcosystemSettings& st = s.settings;
  ifPresent(section, "iteration_time", [&](const json& v) {
    st.iterationTime = numberIn(v, p + ".iteration_time", 0.0, 1e12);
    if (!(st.iterationTime > 0.0)) throw InputError(p + ".iteration_time", "must be a positive number of seconds, got 0");
  });
  ifPresent(section, "spawns_per_type", [&](const json& v) { st.spawnsPerType = integerIn(v, p + ".spawns_per_type", 0, 1000); });
  ifPresent(section, "currents", [&](const json& v) { readCurrents(v, st, s.strokes); });
  ifPresent(section, "fitting", [&](const json& v) { readFitting(v, st.fitting); });
  ifPresent(section, "transport", [&](const json& v) { readTransport(v, st.transport); });
  ifPresent(section, "objects", [&](const json& v) {
    if (!v.is_array()) throw InputError(p + ".objects", "must be a list of objects, got " + shown(v));
    if (v.size() > kMaxEcosystemObjects)
      throw InputError(p + ".objects",
                       "has " + std::to_string(v.size()) + " objects, more than " + std::to_string(kMaxEcosystemObjects));
    for (std::size_t k = 0; k < v.size(); ++k)
      s.objects.push_back(readObject(v[k], p + ".objects[" + std::to_string(k) + "]", s.definitions));
  });
  ifPresent(section, "events", [&](const json& v) { st.events = readEvents(v); });
  ifPresent(section, "surface_temperature",
            [&](const json& v) { st.surfaceTemperature = numberIn(v, p + ".surface_temperature", -100.0, 100.0); });
  ifPresent(section, "temperature_lapse",
            [&](const json& v) { st.temperatureLapse = numberIn(v, p + ".temperature_lapse", -10.0, 10.0); });
  ifPresent(section, "start_time", [&](const json& v) { st.startTime = numberIn(v, p + ".start_time", 0.0, 1e15); });
  ifPresent(section, "erosion", [&](const json& v) {
    s.erosion = readErosionCoupling(v, s.definitions.definitions);
    if (s.terrain.source != EcosystemTerrainSource::Eroded)
      throw InputError(p + ".erosion",
                       std::string("alternates with erosion passes on an eroded terrain, but terrain.initial is '") +
                           terrainSourceName(s.terrain.source) + "' (use 'eroded')");
  });
  return s;
}

json ecosystemSectionJson(const EcosystemSpec& s, double waterLevel) {
  const ecosystem::EcosystemSettings& st = s.settings;
  json objects = json::array();
  for (const ForcedObjectSpec& o : s.objects) {
    json pts = json::array();
    for (const Vec2& q : o.skeleton.points) pts.push_back({q.x, q.y});
    objects.push_back({{"type", o.type}, {"points", pts}, {"forced", o.forced}, {"age", o.age}});
  }
  json j = {{"definitions", definitionsJson(s.definitions.definitions)},
            {"terrain", terrainJson(s.terrain)},
            {"water_level", waterLevel},
            {"iterations", s.iterations},
            {"iteration_time", st.iterationTime},
            {"spawns_per_type", st.spawnsPerType},
            {"currents", currentsJson(st, s.strokes)},
            {"fitting", {{"iterations", st.fitting.iterations}, {"samples", st.fitting.samples}}},
            {"transport", {{"tolerance", st.transport.tolerance}, {"max_steps", st.transport.maxSteps}}},
            {"objects", objects},
            {"events", eventsJson(st.events)},
            {"surface_temperature", st.surfaceTemperature},
            {"temperature_lapse", st.temperatureLapse},
            {"start_time", st.startTime},
            {"seed", s.seed}};
  if (s.erosion) j["erosion"] = erosionCouplingJson(*s.erosion);
  return j;
}

std::optional<std::string> ecosystemInput(const EcosystemSpec& s) {
  if (s.terrain.source == EcosystemTerrainSource::Island) return std::string("island");
  if (s.terrain.source == EcosystemTerrainSource::Eroded) return std::string("erosion");
  return std::nullopt;
}

ecosystem::Ecosystem buildEcosystem(const EcosystemSpec& s, Grid<float> heights, double waterLevel) {
  const GridGeometry g = heights.geometry();
  const double x1 = g.origin.x + (g.nx - 1) * g.cellSize.x, y1 = g.origin.y + (g.ny - 1) * g.cellSize.y;
  for (std::size_t k = 0; k < s.objects.size(); ++k) {
    const std::vector<Vec2>& pts = s.objects[k].skeleton.points;
    for (std::size_t m = 0; m < pts.size(); ++m) {
      if (pts[m].x < g.origin.x || pts[m].x > x1 || pts[m].y < g.origin.y || pts[m].y > y1)
        throw InputError(kRoot + ".objects[" + std::to_string(k) + "].points[" + std::to_string(m) + "]",
                         "lies outside the terrain ([" + valueText(g.origin.x) + ", " + valueText(x1) + "] x [" +
                             valueText(g.origin.y) + ", " + valueText(y1) + "] m)");
    }
  }
  Grid<Vec2> currents = userCurrents(s.strokes, g);  // its errors name their JSON path already
  return within(kRoot, [&] {
    ecosystem::Ecosystem eco(s.definitions, std::move(heights), waterLevel, s.settings);
    eco.setUserCurrents(std::move(currents));
    for (std::size_t k = 0; k < s.objects.size(); ++k)
      within("objects[" + std::to_string(k) + "]",
             [&] { eco.addObject(s.objects[k].typeIndex, s.objects[k].skeleton, s.objects[k].forced, s.objects[k].age); });
    return eco;
  });
}

std::string defaultEcosystemSceneJson() {
  Scene scene = defaultScene();
  scene.island.grid.nx = scene.island.grid.ny = 128;
  json doc = json::parse(sceneToJson(scene));
  doc["ecosystem"] = {{"definitions", "default"},
                      {"terrain", {{"initial", "island"}}},
                      {"iterations", 10},
                      {"iteration_time", 10.0},
                      {"spawns_per_type", 2}};
  return doc.dump(2);
}

}  // namespace Atoll::io
