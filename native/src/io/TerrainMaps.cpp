/// @file TerrainMaps.cpp
/// @brief D8 flow accumulation and the heightmap, masks and data maps of a terrain as EXR and
/// 16-bit PNG files (docs/maps.md).
#include "atoll/io/TerrainMaps.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "atoll/core/Error.h"
#include "atoll/io/Exr.h"
#include "atoll/io/Png.h"
#include "atoll/io/StagedFiles.h"
#include "atoll/island/Region.h"

namespace Atoll::io {
namespace {

using Json = nlohmann::ordered_json;

constexpr double kFull = 65535.0;             // the largest 16-bit sample
constexpr std::uint16_t kChangeZero = 32768;  // the sample of "no change" in change.png
constexpr double kChangeHalfRange = 32767.0;  // samples from zero to +-max|change|

std::string sizeText(int nx, int ny) { return std::to_string(nx) + " x " + std::to_string(ny); }

std::string cellText(std::size_t k, int nx) {
  return "(" + std::to_string(k % static_cast<std::size_t>(nx)) + ", " + std::to_string(k / static_cast<std::size_t>(nx)) + ")";
}

// An empty grid, a bad cell size or a non-finite height is an InputError naming `field`.
void requireHeight(const Grid<float>& height, const std::string& field) {
  const GridGeometry& g = height.geometry();
  if (g.nx <= 0 || g.ny <= 0 || height.size() != g.count())
    throw InputError(field, "grid is empty (" + sizeText(g.nx, g.ny) + ")");
  if (!(std::isfinite(g.cellSize.x) && std::isfinite(g.cellSize.y) && g.cellSize.x > 0 && g.cellSize.y > 0))
    throw InputError(field + ".cellSize",
                     "must be positive and finite, got (" + valueText(g.cellSize.x) + ", " + valueText(g.cellSize.y) + ")");
  for (std::size_t k = 0; k < height.size(); ++k)
    if (!std::isfinite(height.data()[k]))
      throw InputError(field, "height at " + cellText(k, g.nx) + " is not finite (" + valueText(height.data()[k]) + ")");
}

template <class T>
void requireSameSize(const Grid<T>* grid, const Grid<float>& height, const char* field) {
  if (!grid) return;
  if (grid->nx() != height.nx() || grid->ny() != height.ny() || grid->size() != height.size())
    throw InputError(
        field, "grid is " + sizeText(grid->nx(), grid->ny()) + " but the height grid is " + sizeText(height.nx(), height.ny()));
}

// A removed or laid thickness: finite and >= 0.
void requireThickness(const Grid<float>* grid, const char* field) {
  if (!grid) return;
  for (std::size_t k = 0; k < grid->size(); ++k) {
    const float v = grid->data()[k];
    if (!std::isfinite(v))
      throw InputError(field, "value at " + cellText(k, grid->nx()) + " is not finite (" + valueText(v) + ")");
    if (v < 0)
      throw InputError(
          field, "value at " + cellText(k, grid->nx()) + " is negative (" + valueText(v) + " m); it is a thickness >= 0 [m]");
  }
}

// The grid with the height's placement: itself, or a copy in `copy` when its origin or cell size differ.
template <class T>
const Grid<T>* placed(const Grid<T>* grid, const GridGeometry& placement, std::optional<Grid<T>>& copy) {
  if (!grid) return nullptr;
  if (grid->geometry().origin == placement.origin && grid->geometry().cellSize == placement.cellSize) return grid;
  copy.emplace(placement);
  std::copy(grid->values().begin(), grid->values().end(), copy->data());
  return &*copy;
}

// A north-up 16-bit image: pixel (x, row) is sample(k) of grid index k = (ny-1-row)*nx + x.
std::vector<std::uint16_t> northUp16(const GridGeometry& g, const std::function<std::uint16_t(std::size_t)>& sample) {
  const std::size_t nx = static_cast<std::size_t>(g.nx);
  const std::size_t ny = static_cast<std::size_t>(g.ny);
  std::vector<std::uint16_t> image(nx * ny);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, ny), [&](const tbb::blocked_range<std::size_t>& rows) {
    for (std::size_t row = rows.begin(); row != rows.end(); ++row) {
      const std::size_t j = ny - 1 - row;
      for (std::size_t x = 0; x < nx; ++x) image[row * nx + x] = sample(j * nx + x);
    }
  });
  return image;
}

// v in [lo, hi] -> 0..65535 (rounded); all 0 when hi <= lo.
std::uint16_t linear16(double v, double lo, double hi) {
  if (!(hi > lo)) return 0;
  return static_cast<std::uint16_t>(std::clamp(std::round((v - lo) / (hi - lo) * kFull), 0.0, kFull));
}

// An order-preserving unsigned image of a finite float's bits: a < b <=> key(a) < key(b), except
// that -0 sorts just below +0.
std::uint32_t orderedBits(float v) {
  const auto u = std::bit_cast<std::uint32_t>(v);
  return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}

std::string number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

Grid<float> flowAccumulation(const Grid<float>& height) {
  requireHeight(height, "height");
  const GridGeometry& g = height.geometry();
  const int nx = g.nx;
  const int ny = g.ny;
  const std::size_t n = g.count();
  if (n > std::numeric_limits<std::uint32_t>::max())
    throw InputError("height", "grid " + sizeText(nx, ny) + " has too many samples for flow accumulation");

  // The 8 neighbours in a fixed order (equal slopes go to the first) and their distances [m].
  constexpr std::array<int, 8> kDi = {1, -1, 0, 0, 1, -1, 1, -1};
  constexpr std::array<int, 8> kDj = {0, 0, 1, -1, 1, 1, -1, -1};
  const double diagonal = std::hypot(g.cellSize.x, g.cellSize.y);
  const std::array<double, 8> distance = {g.cellSize.x, g.cellSize.x, g.cellSize.y, g.cellSize.y,
                                          diagonal,     diagonal,     diagonal,     diagonal};

  // The receiver of every sample: its steepest strictly lower neighbour, or none.
  constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> receiver(n, kNone);
  tbb::parallel_for(tbb::blocked_range<int>(0, ny), [&](const tbb::blocked_range<int>& rows) {
    for (int j = rows.begin(); j != rows.end(); ++j) {
      for (int i = 0; i < nx; ++i) {
        const double h = height(i, j);
        double steepest = 0.0;
        for (std::size_t k = 0; k < 8; ++k) {
          const int ni = i + kDi[k];
          const int nj = j + kDj[k];
          if (ni < 0 || nj < 0 || ni >= nx || nj >= ny) continue;
          const double drop = h - height(ni, nj);
          if (!(drop > 0.0)) continue;
          const double slope = drop / distance[k];
          if (slope > steepest) {
            steepest = slope;
            receiver[static_cast<std::size_t>(j) * nx + i] = static_cast<std::uint32_t>(static_cast<std::size_t>(nj) * nx + ni);
          }
        }
      }
    }
  });

  // Highest first, ties in index order: the high 32 bits order by descending height, the low
  // ones by index, so the keys are distinct and their order total. A receiver is strictly lower
  // than its giver, so it comes after it: it has all its water before it passes it on.
  std::vector<std::uint64_t> order(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t k = r.begin(); k != r.end(); ++k)
      order[k] = (static_cast<std::uint64_t>(~orderedBits(height.data()[k])) << 32) | static_cast<std::uint64_t>(k);
  });
  tbb::parallel_sort(order.begin(), order.end());

  std::vector<std::uint64_t> water(n, 1);
  for (const std::uint64_t key : order) {
    const auto k = static_cast<std::size_t>(key & 0xFFFFFFFFu);
    if (receiver[k] != kNone) water[receiver[k]] += water[k];
  }
  Grid<float> acc(g);
  for (std::size_t k = 0; k < n; ++k) acc.data()[k] = static_cast<float>(water[k]);
  return acc;
}

std::map<std::string, std::string> writeTerrainMaps(const TerrainMapsInput& in, const std::string& dir, const std::string& stem) {
  if (!in.height) throw InputError("height", "is required");
  const Grid<float>& height = *in.height;
  requireHeight(height, "height");
  if (stem.empty() || stem.find('/') != std::string::npos || stem.find('\\') != std::string::npos || stem == "." || stem == "..")
    throw InputError("stem", "must be a plain file name, got '" + stem + "'");
  requireSameSize(in.regions, height, "regions");
  requireSameSize(in.erosion, height, "erosion");
  requireSameSize(in.deposition, height, "deposition");
  requireThickness(in.erosion, "erosion");
  requireThickness(in.deposition, "deposition");
  const GridGeometry& g = height.geometry();
  const std::size_t n = g.count();

  std::array<bool, island::kRegionCount> present{};
  if (in.regions) {
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint8_t id = in.regions->data()[k];
      if (id >= island::kRegionCount)
        throw InputError("regions", "id " + std::to_string(id) + " at " + cellText(k, g.nx) + " is not a region (0.." +
                                        std::to_string(island::kRegionCount - 1) + ", docs/regions.md)");
      present[id] = true;
    }
  }

  std::optional<Grid<float>> erosionCopy, depositionCopy;
  const Grid<float>* erosion = placed(in.erosion, g, erosionCopy);
  const Grid<float>* deposition = placed(in.deposition, g, depositionCopy);

  const auto [lowest, highest] = std::minmax_element(height.values().begin(), height.values().end());
  const double heightMin = *lowest;
  const double heightMax = *highest;
  const Grid<float> flow = flowAccumulation(height);
  const double flowMax = *std::max_element(flow.values().begin(), flow.values().end());
  auto maxOf = [](const Grid<float>* grid) {
    return grid ? double(*std::max_element(grid->values().begin(), grid->values().end())) : 0.0;
  };
  const double erosionMax = maxOf(erosion);
  const double depositionMax = maxOf(deposition);
  std::optional<Grid<float>> change;
  double changeMax = 0.0;
  if (erosion || deposition) {
    change.emplace(g);
    for (std::size_t k = 0; k < n; ++k) {
      const float c = (deposition ? deposition->data()[k] : 0.0f) - (erosion ? erosion->data()[k] : 0.0f);
      change->data()[k] = c;
      changeMax = std::max(changeMax, std::abs(double(c)));
    }
  }

  StagedFiles staged(dir);
  std::map<std::string, std::string> paths;
  std::vector<std::function<void()>> writes;  // independent files, written in parallel
  Json files = Json::object();
  auto add = [&](const std::string& key, const std::string& suffix, Json entry) {
    const std::string name = stem + "." + suffix;
    paths[key] = staged.target(name);
    Json described = {{"file", name}};
    for (auto& [field, value] : entry.items()) described[field] = std::move(value);
    files[key] = std::move(described);
    return staged.stage(name);
  };
  auto addPng = [&](const std::string& key, const std::string& suffix, Json entry,
                    std::function<std::uint16_t(std::size_t)> sample,
                    std::vector<std::pair<std::string, std::string>> text = {}) {
    entry["format"] = "png";
    entry["bit_depth"] = 16;
    entry["colour"] = "grey";
    const std::string path = add(key, suffix, std::move(entry));
    writes.emplace_back([&g, path, sample = std::move(sample), text = std::move(text)] {
      writePng16(path, g.nx, g.ny, northUp16(g, sample), text);
    });
  };

  // The float heightmap, one channel `Y`.
  const std::string heightExr =
      add("height_exr", "height.exr",
          {{"format", "exr"}, {"pixel_type", "float32"}, {"channels", {{"Y", {{"quantity", "height"}, {"unit", "m"}}}}}});
  writes.emplace_back([&height, heightExr] { writeExr(heightExr, {{"Y", &height, nullptr}}); });

  addPng("height_png", "height.png",
         {{"quantity", "height"},
          {"unit", "m"},
          {"mapping", "linear"},
          {"range", {heightMin, heightMax}},
          {"decode", "height = min + value / 65535 * (max - min)"}},
         [&](std::size_t k) { return linear16(height.data()[k], heightMin, heightMax); },
         {{"atoll:height_min", number(heightMin)}, {"atoll:height_max", number(heightMax)}});

  std::vector<Grid<float>> masks;
  masks.reserve(island::kRegionCount);
  std::vector<std::string> maskNames;
  for (int id = 0; id < island::kRegionCount; ++id) {
    if (!present[static_cast<std::size_t>(id)]) continue;
    const std::string region(island::kRegionNames[static_cast<std::size_t>(id)]);
    const std::uint8_t* ids = in.regions->data();
    addPng("mask_" + region, "mask_" + region + ".png",
           {{"quantity", "mask"},
            {"region", region},
            {"region_id", id},
            {"mapping", "mask"},
            {"range", {0, 1}},
            {"decode", "inside = value == 65535"}},
           [ids, id](std::size_t k) { return ids[k] == id ? std::uint16_t(65535) : std::uint16_t(0); });
    Grid<float>& mask = masks.emplace_back(g);
    for (std::size_t k = 0; k < n; ++k) mask.data()[k] = ids[k] == id ? 1.0f : 0.0f;
    maskNames.push_back("mask_" + region);
  }

  if (erosion)
    addPng("erosion", "erosion.png",
           {{"quantity", "erosion"},
            {"unit", "m"},
            {"mapping", "linear"},
            {"range", {0.0, erosionMax}},
            {"decode", "erosion = value / 65535 * max"}},
           [erosion, erosionMax](std::size_t k) { return linear16(erosion->data()[k], 0.0, erosionMax); });
  if (deposition)
    addPng("sediment", "sediment.png",
           {{"quantity", "deposition"},
            {"unit", "m"},
            {"mapping", "linear"},
            {"range", {0.0, depositionMax}},
            {"decode", "deposition = value / 65535 * max"}},
           [deposition, depositionMax](std::size_t k) { return linear16(deposition->data()[k], 0.0, depositionMax); });
  if (change) {
    const float* c = change->data();
    addPng("change", "change.png",
           {{"quantity", "net change (deposition - erosion)"},
            {"unit", "m"},
            {"mapping", "linear_signed"},
            {"zero", kChangeZero},
            {"range", {-changeMax, changeMax}},
            {"step", changeMax / kChangeHalfRange},
            {"decode", "change = (value - 32768) / 32767 * max_abs"}},
           [c, changeMax](std::size_t k) {
             if (!(changeMax > 0)) return kChangeZero;
             const double v = kChangeZero + std::round(c[k] / changeMax * kChangeHalfRange);
             return static_cast<std::uint16_t>(std::clamp(v, 1.0, kFull));
           });
  }
  addPng("flow", "flow.png",
         {{"quantity", "D8 flow accumulation"},
          {"unit", "cells"},
          {"mapping", "log"},
          {"range", {1.0, flowMax}},
          {"decode", "accumulation = max ** (value / 65535)"}},
         [&flow, flowMax](std::size_t k) {
           if (!(flowMax > 1)) return std::uint16_t(0);
           return static_cast<std::uint16_t>(
               std::clamp(std::round(std::log(double(flow.data()[k])) / std::log(flowMax) * kFull), 0.0, kFull));
         });

  // Every layer in one EXR, named like Houdini's height-field layers.
  std::vector<ExrChannel> layers = {{"height", &height, nullptr}};
  Json channels = {{"height", {{"quantity", "height"}, {"unit", "m"}}}};
  for (std::size_t k = 0; k < masks.size(); ++k) {
    layers.push_back({maskNames[k], &masks[k], nullptr});
    channels[maskNames[k]] = {{"quantity", "mask"}, {"region", maskNames[k].substr(5)}, {"range", {0, 1}}};
  }
  if (erosion) {
    layers.push_back({"erosion", erosion, nullptr});
    channels["erosion"] = {{"quantity", "erosion"}, {"unit", "m"}};
  }
  if (deposition) {
    layers.push_back({"sediment", deposition, nullptr});
    channels["sediment"] = {{"quantity", "deposition"}, {"unit", "m"}};
  }
  if (change) {
    layers.push_back({"change", &*change, nullptr});
    channels["change"] = {{"quantity", "net change (deposition - erosion)"}, {"unit", "m"}};
  }
  layers.push_back({"flow", &flow, nullptr});
  channels["flow"] = {{"quantity", "D8 flow accumulation"}, {"unit", "cells"}};
  const std::string layersExr =
      add("layers", "layers.exr", {{"format", "exr"}, {"pixel_type", "float32"}, {"channels", channels}});
  writes.emplace_back([layers, layersExr] { writeExr(layersExr, layers); });

  const Json document = {
      {"format", "atoll-terrain-maps"},
      {"version", 1},
      {"grid",
       {{"nx", g.nx},
        {"ny", g.ny},
        {"origin", {g.origin.x, g.origin.y}},
        {"cell_size", {g.cellSize.x, g.cellSize.y}},
        {"unit", "m"},
        {"orientation", "image row 0 is the north edge (grid row ny-1), column 0 the west edge (grid column 0)"}}},
      {"height", {{"min", heightMin}, {"max", heightMax}, {"unit", "m"}}},
      {"files", files}};
  paths["json"] = staged.target(stem + ".maps.json");
  const std::string json = staged.stage(stem + ".maps.json");
  writes.emplace_back([json, text = document.dump(2)] { writeTextFile(json, text + "\n"); });

  tbb::parallel_for(std::size_t(0), writes.size(), [&](std::size_t k) { writes[k](); });
  staged.commit();
  return paths;
}

}  // namespace Atoll::io
