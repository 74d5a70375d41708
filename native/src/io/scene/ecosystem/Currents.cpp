#include <algorithm>
#include <cmath>

#include "Readers.h"
#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"
#include "atoll/flow/StrokeFlow.h"

namespace Atoll::io::ecosystem_section {

using namespace json_fields;

namespace {

constexpr double kMaxSpeed = 1e5;  // current speeds [m/s]

CurrentStrokeSpec readStroke(const json& s, const std::string& p) {
  object(s, p);
  allowKeys(s, p, {"points", "speed", "sigma"});
  CurrentStrokeSpec stroke;
  if (!s.contains("points")) throw InputError(p + ".points", "is missing: a stroke needs at least two points");
  stroke.points = points(s["points"], p + ".points");
  if (stroke.points.size() < 2)
    throw InputError(p + ".points", "needs at least two points, got " + std::to_string(stroke.points.size()));
  for (std::size_t k = 0; k < stroke.points.size(); ++k)
    limits::requirePoint(stroke.points[k], p + ".points[" + std::to_string(k) + "]");
  ifPresent(s, "speed", [&](const json& v) { stroke.speed = numberIn(v, p + ".speed", -kMaxSpeed, kMaxSpeed); });
  ifPresent(s, "sigma", [&](const json& v) {
    stroke.sigma = number(v, p + ".sigma");
    limits::requireLength(stroke.sigma, p + ".sigma");
  });
  return stroke;
}

}  // namespace

void readCurrents(const json& c, ecosystem::EcosystemSettings& settings, std::vector<CurrentStrokeSpec>& strokes) {
  const std::string p = kRoot + ".currents";
  object(c, p);
  allowKeys(c, p, {"simulate", "prevailing", "venturi", "strokes"});
  ifPresent(c, "simulate", [&](const json& v) { settings.simulateCurrents = boolean(v, p + ".simulate"); });
  ifPresent(c, "prevailing", [&](const json& v) {
    const Vec2 a = point(v, p + ".prevailing");
    if (std::max(std::abs(a.x), std::abs(a.y)) > kMaxSpeed)
      throw InputError(p + ".prevailing", "must be within " + valueText(kMaxSpeed) + " m/s per component");
    settings.currentSimulation.prevailingWind = a;
  });
  ifPresent(c, "venturi", [&](const json& v) { settings.currentSimulation.venturi = numberIn(v, p + ".venturi", 0.0, 1e3); });
  ifPresent(c, "strokes", [&](const json& v) {
    if (!v.is_array()) throw InputError(p + ".strokes", "must be a list of strokes, got " + shown(v));
    limits::requireStrokeSize(v.size(), p + ".strokes");
    for (std::size_t k = 0; k < v.size(); ++k) strokes.push_back(readStroke(v[k], p + ".strokes[" + std::to_string(k) + "]"));
  });
}

json currentsJson(const ecosystem::EcosystemSettings& settings, const std::vector<CurrentStrokeSpec>& strokes) {
  json list = json::array();
  for (const CurrentStrokeSpec& s : strokes) {
    json pts = json::array();
    for (const Vec2& q : s.points) pts.push_back({q.x, q.y});
    list.push_back({{"points", pts}, {"speed", s.speed}, {"sigma", s.sigma}});
  }
  const Vec2 a = settings.currentSimulation.prevailingWind;
  return {{"simulate", settings.simulateCurrents},
          {"prevailing", {a.x, a.y}},
          {"venturi", settings.currentSimulation.venturi},
          {"strokes", list}};
}

}  // namespace Atoll::io::ecosystem_section

namespace Atoll::io {

Grid<Vec2> userCurrents(const std::vector<CurrentStrokeSpec>& strokes, const GridGeometry& g) {
  if (strokes.empty()) return {};
  std::vector<flow::FlowStroke> flowStrokes;
  for (const CurrentStrokeSpec& s : strokes) flowStrokes.push_back(flow::planarStroke(s.points, 0.0, s.speed, s.sigma));
  // The strokes lie at z = 0 and are sampled there: a thin slab is all the raster needs.
  const double cell = std::min(g.cellSize.x, g.cellSize.y);
  const Box3 region{Vec3(g.origin.x, g.origin.y, -cell),
                    Vec3(g.origin.x + (g.nx - 1) * g.cellSize.x, g.origin.y + (g.ny - 1) * g.cellSize.y, cell)};
  const flow::StrokeFlow field = within("ecosystem.currents", [&] { return flow::StrokeFlow(flowStrokes, region, cell); });
  Grid<Vec2> w(g, Vec2{});
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const Vec2 p = g.position(i, j);
      const Vec3 v = field.velocity(Vec3(p.x, p.y, 0.0));
      w(i, j) = {v.x, v.y};
    }
  }
  return w;
}

}  // namespace Atoll::io
