#include <algorithm>
#include <cmath>

#include "Readers.h"
#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"

namespace Atoll::io::ecosystem_section {

using namespace json_fields;
using Source = EcosystemTerrainSource;

namespace {

// Memory of one environment sample through a run: heights, currents, fitness and fields of
// the objects, the materials' fields and their transport's scratch [bytes].
constexpr double kBytesPerSample = 512.0;

}  // namespace

EcosystemTerrainSpec readTerrain(const json& t) {
  const std::string p = kRoot + ".terrain";
  object(t, p);
  EcosystemTerrainSpec s;
  const std::string initial = t.contains("initial") ? text(t["initial"], p + ".initial") : "island";
  if (initial == "island") {
    s.source = Source::Island;
  } else if (initial == "eroded") {
    s.source = Source::Eroded;
  } else if (initial == "cone") {
    s.source = Source::Cone;
  } else if (initial == "canyon") {
    s.source = Source::Canyon;
    s.height = -5.0;
  } else if (initial == "flat") {
    s.source = Source::Flat;
    s.height = -10.0;
  } else {
    throw InputError(p + ".initial", "'" + initial + "' is not one of island, eroded, cone, canyon, flat");
  }
  switch (s.source) {
    case Source::Island:
    case Source::Eroded:
      allowKeys(t, p, {"initial"});
      return s;
    case Source::Cone:
      allowKeys(t, p, {"initial", "cells", "cell_size", "height", "floor", "radius"});
      break;
    case Source::Canyon:
      allowKeys(t, p, {"initial", "cells", "cell_size", "height", "floor", "width"});
      break;
    case Source::Flat:
      allowKeys(t, p, {"initial", "cells", "cell_size", "height"});
      break;
  }
  ifPresent(t, "cells", [&](const json& v) {
    if (!v.is_array() || v.size() != 2) throw InputError(p + ".cells", "must be [nx, ny], got " + shown(v));
    s.nx = integerIn(v[0], p + ".cells[0]", 2, limits::kMaxGridSide);
    s.ny = integerIn(v[1], p + ".cells[1]", 2, limits::kMaxGridSide);
  });
  ifPresent(t, "cell_size", [&](const json& v) {
    s.cellSize = number(v, p + ".cell_size");
    limits::requireLength(s.cellSize, p + ".cell_size");
  });
  ifPresent(t, "height", [&](const json& v) {
    s.height = number(v, p + ".height");
    limits::requireCoordinate(s.height, p + ".height");
  });
  ifPresent(t, "floor", [&](const json& v) {
    s.floor = number(v, p + ".floor");
    limits::requireCoordinate(s.floor, p + ".floor");
  });
  ifPresent(t, "radius", [&](const json& v) {
    s.radius = number(v, p + ".radius");
    limits::requireLength(s.radius, p + ".radius");
  });
  ifPresent(t, "width", [&](const json& v) {
    s.width = number(v, p + ".width");
    limits::requireLength(s.width, p + ".width");
  });
  if ((s.source == Source::Cone || s.source == Source::Canyon) && !(s.height > s.floor))
    throw InputError(p + ".height", "must be above the floor (" + valueText(s.floor) + " m), got " + valueText(s.height));
  const double samples = double(s.nx) * double(s.ny);
  if (samples > limits::kMaxGridSamples)
    throw InputError(p + ".cells", "has " + valueText(samples) + " samples, more than " + valueText(limits::kMaxGridSamples));
  if (s.cellSize * double(std::max(s.nx, s.ny) - 1) > limits::kMaxLength)
    throw InputError(p + ".cell_size", "makes the terrain wider than " + valueText(limits::kMaxLength) + " m");
  limits::requireMemory(samples * kBytesPerSample, p + ".cells",
                        "an ecosystem of " + std::to_string(s.nx) + " x " + std::to_string(s.ny) + " samples");
  return s;
}

json terrainJson(const EcosystemTerrainSpec& t) {
  json j = {{"initial", terrainSourceName(t.source)}};
  if (t.source == Source::Island || t.source == Source::Eroded) return j;
  j["cells"] = {t.nx, t.ny};
  j["cell_size"] = t.cellSize;
  j["height"] = t.height;
  if (t.source == Source::Cone || t.source == Source::Canyon) j["floor"] = t.floor;
  if (t.source == Source::Cone) j["radius"] = t.radius;
  if (t.source == Source::Canyon) j["width"] = t.width;
  return j;
}

}  // namespace Atoll::io::ecosystem_section

namespace Atoll::io {

const char* terrainSourceName(EcosystemTerrainSource source) {
  switch (source) {
    case EcosystemTerrainSource::Island:
      return "island";
    case EcosystemTerrainSource::Eroded:
      return "eroded";
    case EcosystemTerrainSource::Cone:
      return "cone";
    case EcosystemTerrainSource::Canyon:
      return "canyon";
    case EcosystemTerrainSource::Flat:
      return "flat";
  }
  return "island";
}

Grid<float> syntheticTerrain(const EcosystemTerrainSpec& t) {
  if (t.source == EcosystemTerrainSource::Island || t.source == EcosystemTerrainSource::Eroded)
    throw InputError("ecosystem.terrain.initial", "the island's and the eroded heights come from another section");
  GridGeometry g;
  g.nx = t.nx;
  g.ny = t.ny;
  g.cellSize = {t.cellSize, t.cellSize};
  g.origin = {-0.5 * (t.nx - 1) * t.cellSize, -0.5 * (t.ny - 1) * t.cellSize};
  Grid<float> h(g, static_cast<float>(t.height));
  if (t.source == EcosystemTerrainSource::Flat) return h;
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const Vec2 p = g.position(i, j);
      const double share = t.source == EcosystemTerrainSource::Cone
                               ? std::max(0.0, 1.0 - std::sqrt(p.x * p.x + p.y * p.y) / t.radius)  // 1 at the summit
                               : std::min(1.0, std::abs(p.y) / (0.5 * t.width));                   // 0 on the axis
      h(i, j) = static_cast<float>(t.floor + (t.height - t.floor) * share);
    }
  }
  return h;
}

}  // namespace Atoll::io
