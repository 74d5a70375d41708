/// @file Flows.cpp
/// @brief The flows of an erosion section, one per medium: none, uniform, meander, strokes, terrain_wind, stable_fluids or vdb.
#include "Readers.h"

#include <algorithm>
#include <cmath>

#include "atoll/core/Limits.h"
#include "atoll/flow/FlowFields.h"
#include "atoll/io/Vdb.h"

namespace Atoll::io::erosion_section {

using namespace erosion;
using namespace flow;
using namespace json_fields;

// "refresh_every": k rebuilds a medium's flow every k iterations (0: never).
int refreshInterval(json& f, const std::string& p) {
  if (!f.is_object() || !f.contains("refresh_every")) return 0;
  const int k = integer(f["refresh_every"], p + ".refresh_every");
  if (k < 0 || k > limits::kMaxIterations)
    throw InputError(p + ".refresh_every", "must be 0 (never) or a number of iterations up to 1e4, got " + std::to_string(k));
  f.erase("refresh_every");
  return k;
}

// "uniform": the same velocity everywhere [m/s].
std::unique_ptr<FlowField> uniformFlow(const json& f, const std::string& p) {
  allowKeys(f, p, {"kind", "velocity"});
  if (!f.contains("velocity")) throw InputError(p + ".velocity", "is missing");
  return std::make_unique<UniformFlow>(vec3(f["velocity"], p + ".velocity"));
}

// "meander": the field of Table 5.1, speed * (0, sin(wavenumber * x), 0).
std::unique_ptr<FlowField> meanderFlow(const json& f, const std::string& p) {
  allowKeys(f, p, {"kind", "speed", "wavenumber"});
  const double wavenumber = f.contains("wavenumber") ? number(f["wavenumber"], p + ".wavenumber") : 1.0;
  const double speed = f.contains("speed") ? number(f["speed"], p + ".speed") : 1.0;
  limits::requireRange(wavenumber, -1e6, 1e6, p + ".wavenumber");
  limits::requireRange(speed, -kMaxSpeed, kMaxSpeed, p + ".speed");
  return std::make_unique<MeanderFlow>(wavenumber, speed);
}

// One flow stroke at `sp` ("….strokes[k]"): points, width (sigma) and speed within the limits, a
// spline of at most kMaxCurveSamples samples, two distinct points; `vertical` is the flow's
// vertical_width (sigma_z) [m].
FlowStroke flowStroke(const json& s, const std::string& sp, double vertical, const std::string& p) {
  allowKeys(s, sp, {"points", "width", "speed"});
  FlowStroke fs;
  fs.points = strokePoints(s, sp);
  ifPresent(s, "width", [&](const json& v) { fs.sigma = number(v, sp + ".width"); });
  ifPresent(s, "speed", [&](const json& v) { fs.speed = number(v, sp + ".speed"); });
  limits::requireLength(fs.sigma, sp + ".width");
  limits::requireRange(fs.speed, -kMaxSpeed, kMaxSpeed, sp + ".speed");
  // The stroke is resampled every quarter width along its length (in the scaled space).
  const double along = polylineLength(fs.points) * std::max(1.0, vertical > 0.0 ? fs.sigma / vertical : 1.0);
  if (along / (0.25 * fs.sigma) > limits::kMaxCurveSamples)
    throw InputError(sp + ".width", valueText(fs.sigma) + " m samples the " + valueText(along) + " m stroke " +
                                        valueText(along / (0.25 * fs.sigma)) + " times, at most " +
                                        valueText(limits::kMaxCurveSamples) + " (use a width of at least " +
                                        valueText(4.0 * along / limits::kMaxCurveSamples) + " m)");
  fs.verticalSigma = vertical;
  std::size_t distinct = fs.points.empty() ? 0 : 1;
  for (std::size_t i = 1; i < fs.points.size(); ++i)
    if (glm::length(fs.points[i] - fs.points[i - 1]) > 1e-9) ++distinct;
  if (distinct < 2) throw InputError(sp + ".points", "a flow stroke needs at least 2 distinct points");
  limits::requireLength(vertical, p + ".vertical_width", true);
  return fs;
}

// "strokes": eq. 2.3 in 3D around the strokes, rasterised over the terrain's bounds.
std::unique_ptr<FlowField> strokeFlow(const json& f, const std::string& p, const Built& b) {
  allowKeys(f, p, {"kind", "strokes", "vertical_width"});
  std::vector<FlowStroke> strokes;
  if (!f.contains("strokes")) throw InputError(p + ".strokes", "is missing");
  if (!f["strokes"].is_array()) throw InputError(p + ".strokes", "must be a list of strokes, got " + shown(f["strokes"]));
  const double vertical = f.contains("vertical_width") ? number(f["vertical_width"], p + ".vertical_width") : 0.0;
  for (std::size_t k = 0; k < f["strokes"].size(); ++k)
    strokes.push_back(flowStroke(f["strokes"][k], p + ".strokes[" + std::to_string(k) + "]", vertical, p));
  return within(p, [&] { return std::unique_ptr<FlowField>(std::make_unique<StrokeFlow>(strokes, b.view->bounds())); });
}

// "scales" of the terrain-warped wind: a non-empty list of {radius [m], weight, deviation}.
std::vector<WindScale> windScales(const json& v, const std::string& p) {
  if (!v.is_array() || v.empty()) throw InputError(p + ".scales", "must be a non-empty list of {radius, weight, deviation}");
  std::vector<WindScale> scales;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const std::string q = p + ".scales[" + std::to_string(k) + "]";
    if (!v[k].is_object()) throw InputError(q, "must be an object {radius, weight, deviation}, got " + shown(v[k]));
    allowKeys(v[k], q, {"radius", "weight", "deviation"});
    for (const char* key : {"radius", "weight", "deviation"})
      if (!v[k].contains(key)) throw InputError(q + "." + key, "is missing");
    scales.push_back({lengthAt(v[k]["radius"], q + ".radius"), number(v[k]["weight"], q + ".weight"),
                      number(v[k]["deviation"], q + ".deviation")});
    limits::requireRange(scales.back().weight, 0.0, 1e6, q + ".weight");
    limits::requireRange(scales.back().deviation, 0.0, 1e6, q + ".deviation");
  }
  return scales;
}

// "terrain_wind": the prevailing wind warped by the terrain as it is now (§3.5.3), sped up
// above the water level.
std::unique_ptr<FlowField> terrainWind(const json& f, const std::string& p, const Built& b, double waterLevel) {
  allowKeys(f, p, {"kind", "direction", "speed", "venturi", "scales"});
  TerrainWindParams w;
  const Vec2 dir = f.contains("direction") ? point(f["direction"], p + ".direction") : Vec2{1.0, 0.0};
  const double speed = f.contains("speed") ? number(f["speed"], p + ".speed") : 10.0;
  const double len = length(dir);
  if (!(len > 0.0)) throw InputError(p + ".direction", "must be a non-zero direction");
  w.prevailingWind = dir * (speed / len);
  ifPresent(f, "venturi", [&](const json& v) { w.venturi = number(v, p + ".venturi"); });
  w.referenceHeight = waterLevel;
  // The scales are lengths of the relief the wind turns around (Desertscape: 200 m and 50 m
  // hills), whatever the terrain's extent: metre-sized rocks do not deflect it.
  ifPresent(f, "scales", [&](const json& v) { w.scales = windScales(v, p); });
  limits::requireRange(speed, -kMaxSpeed, kMaxSpeed, p + ".speed");
  return within(p, [&] { return std::unique_ptr<FlowField>(std::make_unique<TerrainWindFlow>(surfaceHeights(b), w)); });
}

// "cells" of a Stable Fluids grid into c: [nx, ny, nz], each in [2, kMaxFluidCellsPerSide], at
// most kMaxFluidCells in all. Returns their number.
double readFluidCells(const json& f, const std::string& p, int c[3]) {
  ifPresent(f, "cells", [&](const json& v) {
    if (!v.is_array() || v.size() != 3) throw InputError(p + ".cells", "must be [nx, ny, nz]");
    for (int k = 0; k < 3; ++k) {
      const std::string q = p + ".cells[" + std::to_string(k) + "]";
      c[k] = integer(v[k], q);
      if (c[k] < 2 || c[k] > limits::kMaxFluidCellsPerSide)
        throw InputError(q, "must be in [2, " + std::to_string(limits::kMaxFluidCellsPerSide) + "], got " + std::to_string(c[k]));
    }
  });
  const double cells = double(c[0]) * c[1] * c[2];
  if (cells > limits::kMaxFluidCells)
    throw InputError(p + ".cells", valueText(cells) + " cells, at most " + valueText(limits::kMaxFluidCells));
  return cells;
}

// "stable_fluids": Stam's solver around the terrain, on cells over its bounds (below the water
// level for the water's flow), run to a quasi-steady field.
std::unique_ptr<FlowField> stableFluidsFlow(const json& f, const std::string& p, const Built& b, double waterLevel) {
  allowKeys(f, p, {"kind", "inflow", "cells", "steps"});
  StableFluidsParams s;
  if (!f.contains("inflow")) throw InputError(p + ".inflow", "is missing");
  s.inflowVelocity = vec3(f["inflow"], p + ".inflow");
  int c[3] = {32, 32, 8};
  const double fluidCells = readFluidCells(f, p, c);
  ifPresent(f, "steps", [&](const json& v) { s.steps = integer(v, p + ".steps"); });
  if (s.steps < 1 || s.steps > limits::kMaxFluidSteps)
    throw InputError(p + ".steps",
                     "must be in [1, " + std::to_string(limits::kMaxFluidSteps) + "], got " + std::to_string(s.steps));
  if (fluidCells * s.steps > kMaxFluidCellSteps)
    throw InputError(p + ".steps", std::to_string(s.steps) + " steps on " + valueText(fluidCells) + " cells are " +
                                       valueText(fluidCells * s.steps) + " cell updates, at most " +
                                       valueText(kMaxFluidCellSteps));
  const Box3 box = b.view->bounds();
  const double top = p.find(".water") != std::string::npos ? std::min(box.max.z, waterLevel) : box.max.z;
  const Vec3 size(box.max.x - box.min.x, box.max.y - box.min.y, top - box.min.z);
  const double voxel = std::max({size.x / c[0], size.y / c[1], size.z / c[2]});
  if (!(voxel > 0.0)) throw InputError(p, "the terrain has no extent below the water level to simulate in");
  const int cap = limits::kMaxFluidCellsPerSide;
  s.grid = {limits::clampedCeil(size.x / voxel, 2, cap), limits::clampedCeil(size.y / voxel, 2, cap),
            limits::clampedCeil(size.z / voxel, 2, cap), box.min + Vec3(0.5 * voxel), voxel};
  return within(p, [&] { return std::unique_ptr<FlowField>(std::make_unique<GridFlow>(StableFluids(s, *b.view).run())); });
}

// "vdb": a vector grid of a VDB file [m/s], times "scale".
std::unique_ptr<FlowField> vdbFlow(const json& f, const std::string& p) {
  allowKeys(f, p, {"kind", "path", "grid", "scale"});
  if (!f.contains("path")) throw InputError(p + ".path", "is missing");
  const std::string grid = f.contains("grid") ? text(f["grid"], p + ".grid") : "vel";
  const std::string path = text(f["path"], p + ".path");
  Grid3<Vec3> v = [&] {
    try {
      return readVdbVectorGrid(path, grid);
    } catch (const IoError& e) {  // about the grid the scene names, or about the file
      const std::string m = e.what();
      const bool aboutGrid = m.find("no grid named") != std::string::npos || m.find(" values, not a ") != std::string::npos;
      throw IoError((aboutGrid ? p + ".grid: " : p + ".path: ") + e.what());
    }
  }();
  if (f.contains("scale")) {
    const double s = number(f["scale"], p + ".scale");
    limits::requireRange(s, -kMaxSpeed, kMaxSpeed, p + ".scale");
    for (Vec3& x : v.values()) x *= s;
  }
  return within(p, [&] { return std::unique_ptr<FlowField>(std::make_unique<GridFlow>(std::move(v))); });
}

// The flow of one medium at `p` ("erosion.flow.air"), null for none.
std::unique_ptr<FlowField> buildFlow(const json& f, const std::string& p, const Built& b, double waterLevel) {
  if (f.is_null()) return nullptr;
  if (!f.is_object() || !f.contains("kind")) throw InputError(p + ".kind", "is missing");
  const std::string kind = text(f["kind"], p + ".kind");
  if (kind == "none") {
    allowKeys(f, p, {"kind"});
    return nullptr;
  }
  if (kind == "uniform") return uniformFlow(f, p);
  if (kind == "meander") return meanderFlow(f, p);
  if (kind == "strokes") return strokeFlow(f, p, b);
  if (kind == "terrain_wind") return terrainWind(f, p, b, waterLevel);
  if (kind == "stable_fluids") return stableFluidsFlow(f, p, b, waterLevel);
  if (kind == "vdb") return vdbFlow(f, p);
  throw InputError(p + ".kind",
                   "'" + kind + "' is not a flow (none, uniform, meander, strokes, terrain_wind, stable_fluids, vdb)");
}

}  // namespace Atoll::io::erosion_section
