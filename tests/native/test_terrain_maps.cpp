/// @file test_terrain_maps.cpp
/// @brief D8 flow accumulation against closed forms (a tilted plane, a bowl, a V-shaped valley)
/// and a brute-force upstream count, and the terrain maps' files decoded by an independent
/// zlib-based PNG reader.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "TempDir.h"
#include "atoll/core/Error.h"
#include "atoll/io/Exr.h"
#include "atoll/io/Png.h"
#include "atoll/io/TerrainMaps.h"

namespace fs = std::filesystem;
using Atoll::Grid;
using Atoll::GridGeometry;
using Atoll::InputError;
using Atoll::IoError;
using Atoll::io::flowAccumulation;
using Atoll::io::TerrainMapsInput;
using Atoll::io::writeTerrainMaps;

namespace {

using TempDir = Atoll::testing::TempDir;

GridGeometry geometry(int nx, int ny, Atoll::Vec2 cell = {1, 1}, Atoll::Vec2 origin = {}) {
  GridGeometry g;
  g.nx = nx;
  g.ny = ny;
  g.cellSize = cell;
  g.origin = origin;
  return g;
}

Grid<float> gridOf(const GridGeometry& g, const std::function<double(int, int)>& f) {
  Grid<float> grid(g);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) grid(i, j) = static_cast<float>(f(i, j));
  return grid;
}

// Samples without a strictly lower neighbour: where the water ends.
std::vector<std::size_t> outlets(const Grid<float>& h) {
  std::vector<std::size_t> out;
  for (int j = 0; j < h.ny(); ++j)
    for (int i = 0; i < h.nx(); ++i) {
      bool lower = false;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const int ni = i + di, nj = j + dj;
          if ((di || dj) && ni >= 0 && nj >= 0 && ni < h.nx() && nj < h.ny() && h(ni, nj) < h(i, j)) lower = true;
        }
      if (!lower) out.push_back(static_cast<std::size_t>(j) * h.nx() + i);
    }
  return out;
}

// ============================================================================ independent PNG reader

std::string readBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

uint32_t be32(const std::string& s, std::size_t at) {
  uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v = (v << 8) | static_cast<uint8_t>(s.at(at + k));
  return v;
}

struct Png16 {
  uint32_t width = 0, height = 0;
  int bitDepth = 0, colourType = -1, interlace = -1;
  std::vector<uint16_t> samples;  // row 0 first
  std::map<std::string, std::string> text;
};

// A 16-bit greyscale PNG decoded with zlib and the five filters of the PNG specification.
Png16 decodePng16(const std::string& path) {
  const std::string s = readBytes(path);
  if (s.substr(0, 8) != std::string("\x89PNG\r\n\x1a\n", 8)) throw std::runtime_error("not a PNG");
  Png16 p;
  std::string idat;
  for (std::size_t at = 8; at + 8 <= s.size();) {
    const uint32_t len = be32(s, at);
    const std::string type = s.substr(at + 4, 4);
    const std::string body = s.substr(at + 8, len);
    if (type == "IHDR") {
      p.width = be32(body, 0);
      p.height = be32(body, 4);
      p.bitDepth = uint8_t(body[8]);
      p.colourType = uint8_t(body[9]);
      p.interlace = uint8_t(body[12]);
    } else if (type == "IDAT") {
      idat += body;
    } else if (type == "tEXt") {
      const std::size_t nul = body.find('\0');
      p.text[body.substr(0, nul)] = body.substr(nul + 1);
    }
    at += 12 + len;
    if (type == "IEND") break;
  }
  if (p.bitDepth != 16 || p.colourType != 0) return p;
  const std::size_t stride = std::size_t(p.width) * 2, bpp = 2;
  std::string raw((stride + 1) * p.height, '\0');
  uLongf outLen = raw.size();
  if (uncompress(reinterpret_cast<Bytef*>(raw.data()), &outLen, reinterpret_cast<const Bytef*>(idat.data()), idat.size()) !=
          Z_OK ||
      outLen != raw.size())
    throw std::runtime_error("bad IDAT");
  std::vector<uint8_t> bytes(stride * p.height);
  for (uint32_t y = 0; y < p.height; ++y) {
    const int filter = uint8_t(raw[y * (stride + 1)]);
    for (std::size_t x = 0; x < stride; ++x) {
      const int v = uint8_t(raw[y * (stride + 1) + 1 + x]);
      const int a = x >= bpp ? bytes[y * stride + x - bpp] : 0;
      const int b = y > 0 ? bytes[(y - 1) * stride + x] : 0;
      const int c = (x >= bpp && y > 0) ? bytes[(y - 1) * stride + x - bpp] : 0;
      int pred = 0;
      if (filter == 1) pred = a;
      if (filter == 2) pred = b;
      if (filter == 3) pred = (a + b) / 2;
      if (filter == 4) {
        const int pp = a + b - c, pa = std::abs(pp - a), pb = std::abs(pp - b), pc = std::abs(pp - c);
        pred = (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
      }
      if (filter > 4) throw std::runtime_error("bad filter");
      bytes[y * stride + x] = uint8_t(v + pred);
    }
  }
  p.samples.resize(std::size_t(p.width) * p.height);
  for (std::size_t k = 0; k < p.samples.size(); ++k) p.samples[k] = uint16_t((bytes[2 * k] << 8) | bytes[2 * k + 1]);
  return p;
}

// Sample of grid (i, j) in a north-up image.
uint16_t pixel(const Png16& png, int i, int j) { return png.samples[(png.height - 1 - j) * png.width + i]; }

template <class F>
void expectInputError(F&& f, const std::string& field, const std::string& fragment) {
  try {
    f();
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

}  // namespace

// ================================================================================== D8 accumulation

TEST(FlowAccumulation, TiltedPlaneCollectsItsRowUpslope) {
  // Rising along +X: every sample drains straight west (the axis drop beats the diagonal one),
  // so sample i collects the nx - i samples east of it, itself included.
  const int nx = 13, ny = 7;
  const Grid<float> h = gridOf(geometry(nx, ny, {2.0, 3.0}), [](int i, int) { return 0.5 * i; });
  const Grid<float> acc = flowAccumulation(h);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) EXPECT_EQ(acc(i, j), float(nx - i)) << i << ", " << j;
}

TEST(FlowAccumulation, PeakGivesEveryCellAtLeastItselfAndBowlGathersAll) {
  const int n = 21, c = 10;
  auto r = [c](int i, int j) { return std::hypot(i - c, j - c); };
  // A cone: the peak receives nothing; every sample holds at least its own cell; the water ends
  // at the outlets (edges), all of it.
  const Grid<float> cone = gridOf(geometry(n, n), [&](int i, int j) { return 100.0 - r(i, j); });
  const Grid<float> down = flowAccumulation(cone);
  EXPECT_EQ(down(c, c), 1.0f);
  for (float v : down.values()) EXPECT_GE(v, 1.0f);
  double atOutlets = 0;
  for (std::size_t k : outlets(cone)) atOutlets += down.data()[k];
  EXPECT_EQ(atOutlets, double(n) * n);
  // Along a ray straight east the samples drain outwards one after the other (the peak's own
  // water goes to one of its 8 neighbours: their slopes tie up to rounding).
  for (int i = c + 2; i < n; ++i) EXPECT_EQ(down(i, c), down(c + 1, c) + float(i - c - 1)) << i;
  // The inverted cone (a bowl): everything drains to its single pit, the centre.
  const Grid<float> bowl = gridOf(geometry(n, n), r);
  const Grid<float> up = flowAccumulation(bowl);
  EXPECT_EQ(up(c, c), float(n * n));
  ASSERT_EQ(outlets(bowl).size(), 1u);
}

TEST(FlowAccumulation, ValleyLineCollectsBothSides) {
  // h = |i - c| + 0.1 j: the sides drain straight into the valley line i = c, which drains south
  // to its outlet at j = 0.
  const int nx = 15, ny = 11, c = 7;
  const Grid<float> h = gridOf(geometry(nx, ny), [&](int i, int j) { return std::abs(i - c) + 0.1 * j; });
  const Grid<float> acc = flowAccumulation(h);
  for (int j = 0; j < ny; ++j) {
    EXPECT_EQ(acc(c, j), float((ny - j) * nx)) << j;
    for (int i = 0; i < nx; ++i)
      if (i != c) EXPECT_EQ(acc(i, j), float(i < c ? i + 1 : nx - i)) << i << ", " << j;
  }
  const std::vector<std::size_t> out = outlets(h);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0], std::size_t(c));
  EXPECT_EQ(acc.data()[out[0]], float(nx * ny));
}

TEST(FlowAccumulation, MatchesABruteForceUpstreamCountAndIsDeterministic) {
  // Random heights (no two equal): each sample's receiver found here with its own loop over
  // the 8 neighbours and real distances, then every sample's upstream area counted by walking
  // each sample's path down to its end.
  const GridGeometry g = geometry(37, 23, {1.5, 0.75});
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  const Grid<float> h = gridOf(g, [&](int i, int j) { return u(rng) + 0.05 * (i + j); });
  std::vector<long> receiver(g.count(), -1);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      double best = 0;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const int ni = i + di, nj = j + dj;
          if ((!di && !dj) || ni < 0 || nj < 0 || ni >= g.nx || nj >= g.ny) continue;
          const double d = std::hypot(di * g.cellSize.x, dj * g.cellSize.y);
          const double s = (double(h(i, j)) - h(ni, nj)) / d;
          if (s > best) best = s, receiver[std::size_t(j) * g.nx + i] = long(std::size_t(nj) * g.nx + ni);
        }
    }
  std::vector<float> expected(g.count(), 0.0f);
  for (std::size_t k = 0; k < g.count(); ++k)
    for (long at = long(k); at >= 0; at = receiver[std::size_t(at)]) expected[std::size_t(at)] += 1.0f;
  const Grid<float> acc = flowAccumulation(h);
  EXPECT_EQ(acc.values(), expected);
  double atOutlets = 0;
  for (std::size_t k : outlets(h)) atOutlets += acc.data()[k];
  EXPECT_EQ(atOutlets, double(g.count()));
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    EXPECT_EQ(flowAccumulation(h).values(), acc.values());
  }
}

TEST(FlowAccumulation, FlatsAndTerracesKeepTheirWater) {
  // A flat: no sample has a lower neighbour. Terraces of equal heights with a step: the upper
  // terrace's edge row gives to the lower one only straight across the step.
  const Grid<float> flat(geometry(6, 4), 3.0f);
  const Grid<float> still = flowAccumulation(flat);
  for (float v : still.values()) EXPECT_EQ(v, 1.0f);
  const Grid<float> step = gridOf(geometry(4, 4), [](int, int j) { return j >= 2 ? 1.0 : 0.0; });
  const Grid<float> acc = flowAccumulation(step);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(acc(i, 3), 1.0f);
    EXPECT_EQ(acc(i, 2), 1.0f);
    EXPECT_EQ(acc(i, 1), 2.0f);
    EXPECT_EQ(acc(i, 0), 1.0f);
  }
}

TEST(FlowAccumulation, BadInputs) {
  expectInputError([] { flowAccumulation(Grid<float>()); }, "height", "empty");
  Grid<float> h(geometry(3, 3), 1.0f);
  h(1, 2) = std::numeric_limits<float>::quiet_NaN();
  expectInputError([&] { flowAccumulation(h); }, "height", "(1, 2)");
}

// ======================================================================================= the files

TEST(TerrainMaps, WritesEveryMapDecodedIndependently) {
  TempDir dir;
  const GridGeometry g = geometry(9, 6, {2.0, 4.0}, {-10.0, 20.0});
  const Grid<float> height = gridOf(g, [](int i, int j) { return -5.0 + 1.5 * i + 0.25 * j * j; });
  Grid<uint8_t> regions(g);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) regions(i, j) = i < 3 ? 0 : (i < 6 ? 2 : 6);  // island, lagoon, abyss
  const Grid<float> erosion = gridOf(g, [](int i, int) { return i < 4 ? 0.5 * i : 0.0; });
  const Grid<float> deposition = gridOf(g, [](int i, int j) { return i >= 4 ? 0.1 * (i + j) : 0.0; });
  TerrainMapsInput in{&height, &regions, &erosion, &deposition};
  const auto paths = writeTerrainMaps(in, dir.file("maps"), "t");

  const std::vector<std::string> keys = {"height_exr", "height_png", "mask_island", "mask_lagoon", "mask_abyss", "erosion",
                                         "sediment",   "change",     "flow",        "layers",      "json"};
  EXPECT_EQ(paths.size(), keys.size());
  for (const auto& k : keys) {
    ASSERT_TRUE(paths.count(k)) << k;
    EXPECT_TRUE(fs::is_regular_file(paths.at(k))) << k;
  }
  EXPECT_EQ(paths.at("mask_lagoon"), dir.file("maps/t.mask_lagoon.png"));
  EXPECT_EQ(paths.at("sediment"), dir.file("maps/t.sediment.png"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.file("maps")), fs::directory_iterator()), long(keys.size()));

  // The heightmap: min..max over 0..65535, within half a step, with the range in tEXt chunks.
  const double lo = -5.0, hi = -5.0 + 1.5 * 8 + 0.25 * 25;
  const Png16 hp = decodePng16(paths.at("height_png"));
  ASSERT_EQ(hp.bitDepth, 16);
  ASSERT_EQ(hp.colourType, 0);
  EXPECT_EQ(hp.interlace, 0);
  ASSERT_EQ(hp.width, 9u);
  ASSERT_EQ(hp.height, 6u);
  EXPECT_DOUBLE_EQ(std::stod(hp.text.at("atoll:height_min")), lo);
  EXPECT_DOUBLE_EQ(std::stod(hp.text.at("atoll:height_max")), hi);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i)
      EXPECT_NEAR(lo + pixel(hp, i, j) / 65535.0 * (hi - lo), height(i, j), 0.5 * (hi - lo) / 65535 + 1e-9);
  EXPECT_EQ(pixel(hp, 0, 0), 0);
  EXPECT_EQ(pixel(hp, 8, 5), 65535);

  // Masks, erosion, sediment, change and flow, sample by sample.
  const Png16 lagoon = decodePng16(paths.at("mask_lagoon"));
  const Png16 ero = decodePng16(paths.at("erosion"));
  const Png16 sed = decodePng16(paths.at("sediment"));
  const Png16 change = decodePng16(paths.at("change"));
  const Png16 flow = decodePng16(paths.at("flow"));
  const Grid<float> acc = flowAccumulation(height);
  const double accMax = *std::max_element(acc.values().begin(), acc.values().end());
  const double sedMax = 0.1 * (8 + 5), eroMax = 1.5, changeMax = std::max(sedMax, eroMax);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      EXPECT_EQ(pixel(lagoon, i, j), regions(i, j) == 2 ? 65535 : 0);
      EXPECT_NEAR(pixel(ero, i, j) / 65535.0 * eroMax, erosion(i, j), 0.5 * eroMax / 65535 + 1e-7);
      EXPECT_NEAR(pixel(sed, i, j) / 65535.0 * sedMax, deposition(i, j), 0.5 * sedMax / 65535 + 1e-7);
      EXPECT_NEAR((pixel(change, i, j) - 32768.0) / 32767.0 * changeMax, deposition(i, j) - erosion(i, j),
                  0.5 * changeMax / 32767 + 1e-7);
      EXPECT_NEAR(std::pow(accMax, pixel(flow, i, j) / 65535.0), acc(i, j), 1e-3 * acc(i, j));
    }

  // The float heightmap holds the heights exactly in one channel Y; the layers as Houdini names them.
  const Atoll::io::ExrImage he = Atoll::io::readExr(paths.at("height_exr"));
  ASSERT_EQ(he.floats.size(), 1u);
  EXPECT_EQ(he.floats.at("Y").values(), height.values());
  const Atoll::io::ExrImage layers = Atoll::io::readExr(paths.at("layers"));
  EXPECT_EQ(layers.floats.size(), 8u);  // height, 3 masks, erosion, sediment, change, flow
  EXPECT_EQ(layers.floats.at("height").values(), height.values());
  EXPECT_EQ(layers.floats.at("erosion").values(), erosion.values());
  EXPECT_EQ(layers.floats.at("sediment").values(), deposition.values());
  EXPECT_EQ(layers.floats.at("flow").values(), acc.values());
  for (std::size_t k = 0; k < g.count(); ++k) {
    EXPECT_EQ(layers.floats.at("mask_abyss").data()[k], regions.data()[k] == 6 ? 1.0f : 0.0f);
    EXPECT_EQ(layers.floats.at("change").data()[k], deposition.data()[k] - erosion.data()[k]);
  }
  EXPECT_EQ(layers.geometry.origin.x, -10.0);
  EXPECT_EQ(layers.geometry.cellSize.y, 4.0);

  // The sidecar describes the grid and every file's mapping.
  const auto json = nlohmann::json::parse(readBytes(paths.at("json")));
  EXPECT_EQ(json["grid"]["nx"], 9);
  EXPECT_EQ(json["grid"]["ny"], 6);
  EXPECT_EQ(json["grid"]["origin"], nlohmann::json({-10.0, 20.0}));
  EXPECT_EQ(json["grid"]["cell_size"], nlohmann::json({2.0, 4.0}));
  EXPECT_EQ(json["height"]["min"].get<double>(), lo);
  EXPECT_EQ(json["height"]["max"].get<double>(), hi);
  EXPECT_EQ(json["files"]["height_png"]["range"], nlohmann::json({lo, hi}));
  EXPECT_EQ(json["files"]["mask_abyss"]["region_id"], 6);
  EXPECT_FLOAT_EQ(json["files"]["sediment"]["range"][1].get<float>(), float(sedMax));
  EXPECT_EQ(json["files"]["flow"]["range"][1].get<double>(), accMax);
  EXPECT_EQ(json["files"]["change"]["zero"], 32768);
  EXPECT_EQ(json["files"]["height_exr"]["file"], "t.height.exr");
  EXPECT_TRUE(json["files"]["layers"]["channels"].contains("mask_island"));
  EXPECT_FALSE(json["files"]["layers"]["channels"].contains("mask_beach"));
}

TEST(TerrainMaps, HeightAloneAndFlatTerrain) {
  TempDir dir;
  const Grid<float> flat(geometry(5, 4), 2.5f);
  const auto paths = writeTerrainMaps({&flat}, dir.file("out"), "flat");
  EXPECT_EQ(paths.size(), 5u);  // height_exr, height_png, flow, layers, json
  EXPECT_FALSE(paths.count("erosion"));
  const Png16 hp = decodePng16(paths.at("height_png"));
  for (uint16_t v : hp.samples) EXPECT_EQ(v, 0);
  EXPECT_EQ(hp.text.at("atoll:height_min"), "2.5");
  EXPECT_EQ(hp.text.at("atoll:height_max"), "2.5");
  for (uint16_t v : decodePng16(paths.at("flow")).samples) EXPECT_EQ(v, 0);
  EXPECT_EQ(Atoll::io::readExr(paths.at("layers")).floats.size(), 2u);  // height, flow
}

TEST(TerrainMaps, BadInputsWriteNothing) {
  TempDir dir;
  const GridGeometry g = geometry(4, 3);
  const Grid<float> height(g, 1.0f);
  const std::string out = dir.file("out");
  expectInputError([&] { writeTerrainMaps({}, out, "t"); }, "height", "required");
  const Grid<float> empty;
  expectInputError([&] { writeTerrainMaps({&empty}, out, "t"); }, "height", "empty");
  Grid<float> nan = height;
  nan(3, 1) = std::numeric_limits<float>::infinity();
  expectInputError([&] { writeTerrainMaps({&nan}, out, "t"); }, "height", "(3, 1)");
  const Grid<uint8_t> smallRegions(geometry(3, 3));
  expectInputError([&] { writeTerrainMaps({&height, &smallRegions}, out, "t"); }, "regions", "3 x 3");
  Grid<uint8_t> badId(g);
  badId(1, 1) = 7;
  expectInputError([&] { writeTerrainMaps({&height, &badId}, out, "t"); }, "regions", "id 7");
  Grid<float> negative(g, 0.0f);
  negative(2, 0) = -0.25f;
  expectInputError([&] { writeTerrainMaps({&height, nullptr, &negative}, out, "t"); }, "erosion", "negative");
  expectInputError([&] { writeTerrainMaps({&height, nullptr, nullptr, &negative}, out, "t"); }, "deposition", "-0.25");
  const Grid<float> wide(geometry(5, 3));
  expectInputError([&] { writeTerrainMaps({&height, nullptr, &wide}, out, "t"); }, "erosion", "5 x 3");
  expectInputError([&] { writeTerrainMaps({&height}, out, "a/b"); }, "stem", "a/b");
  EXPECT_FALSE(fs::exists(out));

  // An unwritable folder is an IoError naming it; a target that is a folder leaves nothing behind.
  try {
    writeTerrainMaps({&height}, "/proc/atoll_maps", "t");
    ADD_FAILURE() << "no IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/atoll_maps"), std::string::npos) << e.what();
  }
  fs::create_directories(dir.file("busy/t.flow.png"));
  EXPECT_THROW(writeTerrainMaps({&height}, dir.file("busy"), "t"), IoError);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.file("busy")), fs::directory_iterator()), 1);
}

TEST(Png16, BigEndianSamplesAndTextChunks) {
  TempDir dir;
  const std::vector<uint16_t> samples = {0, 1, 255, 256, 0x1234, 65535};
  Atoll::io::writePng16(dir.file("a.png"), 3, 2, samples, {{"atoll:note", "hello"}});
  const Png16 p = decodePng16(dir.file("a.png"));
  EXPECT_EQ(p.bitDepth, 16);
  EXPECT_EQ(p.colourType, 0);
  EXPECT_EQ(p.samples, samples);
  EXPECT_EQ(p.text.at("atoll:note"), "hello");
  expectInputError([&] { Atoll::io::writePng16(dir.file("b.png"), 4, 2, samples); }, "gray", "8");
  expectInputError([&] { Atoll::io::writePng16(dir.file("b.png"), 3, 2, samples, {{"", "x"}}); }, "text", "keyword");
}
