/// @file test_io.cpp
/// @brief Tests of the EXR, PNG, PLY and VDB writers and of height-field meshing, checked
/// against independent decoders (zlib-based EXR/PNG parsers here) and closed-form counts.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <unistd.h>
#include <zlib.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "TempDir.h"
#include "atoll/core/Error.h"
#include "atoll/io/Exr.h"
#include "atoll/io/Ply.h"
#include "atoll/io/Png.h"
#include "atoll/io/Vdb.h"
#include "atoll/mesh/HeightFieldMesh.h"

namespace fs = std::filesystem;
using Atoll::Grid;
using Atoll::GridGeometry;
using Atoll::InputError;
using Atoll::IoError;

namespace {

using TempDir = Atoll::testing::TempDir;

const std::string kUnwritable = "/nonexistent_atoll_dir/sub/out";

std::string readBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

uint32_t le32(const std::string& s, std::size_t at) {
  uint32_t v = 0;
  for (int k = 3; k >= 0; --k) v = (v << 8) | static_cast<uint8_t>(s.at(at + k));
  return v;
}
uint64_t le64(const std::string& s, std::size_t at) { return uint64_t(le32(s, at)) | (uint64_t(le32(s, at + 4)) << 32); }
uint32_t be32(const std::string& s, std::size_t at) {
  uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v = (v << 8) | static_cast<uint8_t>(s.at(at + k));
  return v;
}
double leDouble(const std::string& s, std::size_t at) { return std::bit_cast<double>(le64(s, at)); }

template <class T>
bool bitEqual(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

// ---------------------------------------------------------------------------------------------
// A minimal, independent EXR decoder (single-part scanline files, NONE or ZIP compression),
// written from the OpenEXR file-layout documentation, to check what writeExr puts on disk.
struct RawExr {
  struct Channel {
    std::string name;
    int type = -1;  // 0 UINT, 1 HALF, 2 FLOAT
  };
  std::vector<Channel> channels;  // in file order (sorted by name)
  std::map<std::string, std::string> attrTypes;
  std::map<std::string, std::string> attrValues;
  int compression = -1;
  int width = 0, height = 0;
  /// pixels[channel][row * width + x] as raw 32-bit words (row 0 = first line in the file)
  std::map<std::string, std::vector<uint32_t>> pixels;
};

RawExr decodeExr(const std::string& path) {
  const std::string s = readBytes(path);
  RawExr r;
  if (s.size() < 8 || le32(s, 0) != 20000630u) throw std::runtime_error("bad EXR magic");
  std::size_t at = 8;
  while (s.at(at) != '\0') {
    const std::size_t nameEnd = s.find('\0', at);
    const std::string name = s.substr(at, nameEnd - at);
    const std::size_t typeEnd = s.find('\0', nameEnd + 1);
    const std::string type = s.substr(nameEnd + 1, typeEnd - nameEnd - 1);
    const uint32_t size = le32(s, typeEnd + 1);
    const std::string value = s.substr(typeEnd + 5, size);
    r.attrTypes[name] = type;
    r.attrValues[name] = value;
    at = typeEnd + 5 + size;
  }
  ++at;
  const std::string& cl = r.attrValues.at("channels");
  for (std::size_t p = 0; cl.at(p) != '\0';) {
    const std::size_t e = cl.find('\0', p);
    RawExr::Channel c;
    c.name = cl.substr(p, e - p);
    c.type = static_cast<int>(le32(cl, e + 1));
    r.channels.push_back(c);
    p = e + 1 + 16;
  }
  r.compression = static_cast<uint8_t>(r.attrValues.at("compression").at(0));
  const std::string& dw = r.attrValues.at("dataWindow");
  const int x0 = static_cast<int>(le32(dw, 0)), y0 = static_cast<int>(le32(dw, 4));
  r.width = static_cast<int>(le32(dw, 8)) - x0 + 1;
  r.height = static_cast<int>(le32(dw, 12)) - y0 + 1;
  const int linesPerChunk = r.compression == 0 ? 1 : 16;
  if (r.compression != 0 && r.compression != 3) throw std::runtime_error("unsupported compression");
  const int chunks = (r.height + linesPerChunk - 1) / linesPerChunk;
  for (const auto& c : r.channels) r.pixels[c.name].resize(std::size_t(r.width) * r.height);
  for (int k = 0; k < chunks; ++k) {
    const std::size_t off = le64(s, at + 8 * k);
    const int y = static_cast<int>(le32(s, off)) - y0;
    const uint32_t packed = le32(s, off + 4);
    const int lines = std::min(linesPerChunk, r.height - y);
    const std::size_t rawSize = std::size_t(lines) * r.width * 4 * r.channels.size();
    std::string raw(rawSize, '\0');
    if (packed == rawSize) {
      raw = s.substr(off + 8, packed);
    } else {
      std::string tmp(rawSize, '\0');
      uLongf outLen = rawSize;
      if (uncompress(reinterpret_cast<Bytef*>(tmp.data()), &outLen, reinterpret_cast<const Bytef*>(s.data() + off + 8), packed) !=
              Z_OK ||
          outLen != rawSize) {
        throw std::runtime_error("zlib failure");
      }
      for (std::size_t i = 1; i < tmp.size(); ++i) tmp[i] = char(uint8_t(tmp[i - 1]) + uint8_t(tmp[i]) - 128);
      const std::size_t half = (rawSize + 1) / 2;
      for (std::size_t i = 0; i < rawSize; ++i) raw[i] = (i % 2 == 0) ? tmp[i / 2] : tmp[half + i / 2];
    }
    std::size_t p = 0;
    for (int l = 0; l < lines; ++l) {
      for (const auto& c : r.channels) {
        for (int x = 0; x < r.width; ++x, p += 4) r.pixels[c.name][std::size_t(y + l) * r.width + x] = le32(raw, p);
      }
    }
  }
  return r;
}

// ---------------------------------------------------------------------------------------------
// A minimal, independent PNG decoder for 8-bit RGB, non-interlaced files.
struct RawPng {
  uint32_t width = 0, height = 0;
  int bitDepth = 0, colourType = -1, interlace = -1;
  std::vector<uint8_t> rgb;
};

RawPng decodePng(const std::string& path) {
  const std::string s = readBytes(path);
  RawPng p;
  std::string idat;
  std::size_t at = 8;
  while (at + 8 <= s.size()) {
    const uint32_t len = be32(s, at);
    const std::string type = s.substr(at + 4, 4);
    if (type == "IHDR") {
      p.width = be32(s, at + 8);
      p.height = be32(s, at + 12);
      p.bitDepth = uint8_t(s[at + 16]);
      p.colourType = uint8_t(s[at + 17]);
      p.interlace = uint8_t(s[at + 20]);
    } else if (type == "IDAT") {
      idat += s.substr(at + 8, len);
    }
    at += 12 + len;
    if (type == "IEND") break;
  }
  const std::size_t stride = std::size_t(p.width) * 3;
  std::string raw((stride + 1) * p.height, '\0');
  uLongf outLen = raw.size();
  if (uncompress(reinterpret_cast<Bytef*>(raw.data()), &outLen, reinterpret_cast<const Bytef*>(idat.data()), idat.size()) !=
          Z_OK ||
      outLen != raw.size()) {
    throw std::runtime_error("bad IDAT");
  }
  p.rgb.assign(stride * p.height, 0);
  for (uint32_t y = 0; y < p.height; ++y) {
    const int filter = uint8_t(raw[y * (stride + 1)]);
    for (std::size_t x = 0; x < stride; ++x) {
      const int v = uint8_t(raw[y * (stride + 1) + 1 + x]);
      const int a = x >= 3 ? p.rgb[y * stride + x - 3] : 0;
      const int b = y > 0 ? p.rgb[(y - 1) * stride + x] : 0;
      const int c = (x >= 3 && y > 0) ? p.rgb[(y - 1) * stride + x - 3] : 0;
      int pred = 0;
      switch (filter) {
        case 0:
          pred = 0;
          break;
        case 1:
          pred = a;
          break;
        case 2:
          pred = b;
          break;
        case 3:
          pred = (a + b) / 2;
          break;
        case 4: {
          const int pp = a + b - c, pa = std::abs(pp - a), pb = std::abs(pp - b), pc = std::abs(pp - c);
          pred = (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
          break;
        }
        default:
          throw std::runtime_error("bad filter");
      }
      p.rgb[y * stride + x] = uint8_t(v + pred);
    }
  }
  return p;
}

GridGeometry geometry(int nx, int ny, Atoll::Vec2 origin = {}, Atoll::Vec2 cell = {1, 1}) {
  GridGeometry g;
  g.nx = nx;
  g.ny = ny;
  g.origin = origin;
  g.cellSize = cell;
  return g;
}

template <class F>
void expectInputError(F&& f, const std::string& field, const std::string& fragment) {
  try {
    f();
    ADD_FAILURE() << "no InputError thrown (expected field " << field << ")";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

template <class F>
void expectIoError(F&& f, const std::string& path) {
  try {
    f();
    ADD_FAILURE() << "no IoError thrown for " << path;
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

}  // namespace

// ============================================================================================ EXR

TEST(Exr, RoundTripIsBitExactWithGeometry) {
  TempDir dir;
  const GridGeometry g = geometry(7, 5, {1234.5, -987.25}, {0.5, 2.0});
  Grid<float> h(g), f2(g);
  Grid<uint32_t> ids(g);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      h(i, j) = std::ldexp(float(i * 31 + j * 7) + 0.1f, (i - j)) * ((i + j) % 2 ? -1.f : 1.f);
      f2(i, j) = float(i) - 100.f * float(j);
      ids(i, j) = 0xFFFFFFF0u + uint32_t(i + 3 * j) % 16u;
    }
  }
  h(0, 0) = -0.0f;
  h(1, 0) = std::numeric_limits<float>::denorm_min();
  h(2, 0) = std::numeric_limits<float>::infinity();
  h(3, 0) = std::numeric_limits<float>::max();
  const std::string path = dir.file("a.exr");
  Atoll::io::writeExr(path, {{"height", &h, nullptr}, {"region", nullptr, &ids}, {"B", &f2, nullptr}});
  const Atoll::io::ExrImage img = Atoll::io::readExr(path);
  EXPECT_EQ(img.geometry.nx, 7);
  EXPECT_EQ(img.geometry.ny, 5);
  EXPECT_EQ(img.geometry.origin, g.origin);
  EXPECT_EQ(img.geometry.cellSize, g.cellSize);
  ASSERT_EQ(img.floats.size(), 2u);
  ASSERT_EQ(img.uints.size(), 1u);
  EXPECT_TRUE(bitEqual(img.floats.at("height").values(), h.values()));
  EXPECT_TRUE(bitEqual(img.floats.at("B").values(), f2.values()));
  EXPECT_TRUE(bitEqual(img.uints.at("region").values(), ids.values()));
  EXPECT_EQ(img.floats.at("height").geometry().origin, g.origin);
}

TEST(Exr, FileIsZipScanlineNorthUpWithTypedChannelsAndAttributes) {
  TempDir dir;
  // Tall enough for several 16-line ZIP chunks.
  const GridGeometry g = geometry(9, 37, {-5.0, 10.0}, {1.5, 0.25});
  Grid<float> h(g);
  Grid<uint32_t> ids(g);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      h(i, j) = 0.125f * float(j) + 1000.f * float(i);
      ids(i, j) = uint32_t(j) * 100000u + uint32_t(i);
    }
  }
  const std::string path = dir.file("b.exr");
  Atoll::io::writeExr(path, {{"z", &h, nullptr}, {"id", nullptr, &ids}});
  const RawExr raw = decodeExr(path);
  EXPECT_EQ(raw.compression, 3);  // ZIP_COMPRESSION
  EXPECT_EQ(raw.attrTypes.count("tiles"), 0u);
  EXPECT_EQ(raw.width, 9);
  EXPECT_EQ(raw.height, 37);
  ASSERT_EQ(raw.channels.size(), 2u);
  EXPECT_EQ(raw.channels[0].name, "id");
  EXPECT_EQ(raw.channels[0].type, 0);  // UINT
  EXPECT_EQ(raw.channels[1].name, "z");
  EXPECT_EQ(raw.channels[1].type, 2);  // FLOAT
  ASSERT_EQ(raw.attrTypes.at("atoll:origin"), "v2d");
  ASSERT_EQ(raw.attrTypes.at("atoll:cellSize"), "v2d");
  EXPECT_EQ(leDouble(raw.attrValues.at("atoll:origin"), 0), -5.0);
  EXPECT_EQ(leDouble(raw.attrValues.at("atoll:origin"), 8), 10.0);
  EXPECT_EQ(leDouble(raw.attrValues.at("atoll:cellSize"), 0), 1.5);
  EXPECT_EQ(leDouble(raw.attrValues.at("atoll:cellSize"), 8), 0.25);
  // Image row 0 is the north edge: grid row j = ny - 1.
  for (int row = 0; row < g.ny; ++row) {
    const int j = g.ny - 1 - row;
    for (int i = 0; i < g.nx; ++i) {
      EXPECT_EQ(raw.pixels.at("id")[std::size_t(row) * 9 + i], ids(i, j)) << row << "," << i;
      EXPECT_EQ(raw.pixels.at("z")[std::size_t(row) * 9 + i], std::bit_cast<uint32_t>(h(i, j)));
    }
  }
}

TEST(Exr, BadInputsAndPaths) {
  TempDir dir;
  Grid<float> a(geometry(4, 3)), b(geometry(3, 4)), empty;
  Grid<uint32_t> u(geometry(4, 3));
  const std::string p = dir.file("c.exr");
  expectInputError([&] { Atoll::io::writeExr(p, {}); }, "channels", "empty");
  expectInputError([&] { Atoll::io::writeExr(p, {{"a", &a, nullptr}, {"b", &b, nullptr}}); }, "channels[1]", "3 x 4");
  expectInputError([&] { Atoll::io::writeExr(p, {{"a", &a, &u}}); }, "channels[0]", "exactly one");
  expectInputError([&] { Atoll::io::writeExr(p, {{"a", nullptr, nullptr}}); }, "channels[0]", "exactly one");
  expectInputError([&] { Atoll::io::writeExr(p, {{"a", &a, nullptr}, {"a", nullptr, &u}}); }, "channels[1].name", "duplicate");
  expectInputError([&] { Atoll::io::writeExr(p, {{"", &a, nullptr}}); }, "channels[0].name", "empty");
  expectInputError([&] { Atoll::io::writeExr(p, {{"e", &empty, nullptr}}); }, "channels[0]", "empty");
  expectIoError([&] { Atoll::io::writeExr(kUnwritable + ".exr", {{"a", &a, nullptr}}); }, kUnwritable + ".exr");
  expectIoError([&] { Atoll::io::readExr(dir.file("missing.exr")); }, dir.file("missing.exr"));
  std::ofstream(dir.file("junk.exr")) << "not an exr";
  expectIoError([&] { Atoll::io::readExr(dir.file("junk.exr")); }, dir.file("junk.exr"));
}

// ============================================================================================ PNG

TEST(Png, SignatureHeaderAndPixelsTopRowFirst) {
  TempDir dir;
  const int w = 5, h = 3;
  std::vector<uint8_t> rgb(w * h * 3);
  for (std::size_t k = 0; k < rgb.size(); ++k) rgb[k] = uint8_t(k * 37 + 11);
  const std::string path = dir.file("a.png");
  Atoll::io::writePng(path, w, h, rgb);
  const std::string bytes = readBytes(path);
  ASSERT_GE(bytes.size(), 33u);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(be32(bytes, 8), 13u);
  EXPECT_EQ(bytes.substr(12, 4), "IHDR");
  EXPECT_EQ(be32(bytes, 16), uint32_t(w));
  EXPECT_EQ(be32(bytes, 20), uint32_t(h));
  const RawPng png = decodePng(path);
  EXPECT_EQ(png.bitDepth, 8);
  EXPECT_EQ(png.colourType, 2);
  EXPECT_EQ(png.interlace, 0);
  EXPECT_EQ(png.rgb, rgb);
}

TEST(Png, BadInputsAndPaths) {
  std::vector<uint8_t> rgb(12);
  expectInputError([&] { Atoll::io::writePng("/tmp/x.png", 0, 4, rgb); }, "width", "0");
  expectInputError([&] { Atoll::io::writePng("/tmp/x.png", 2, -1, rgb); }, "height", "-1");
  expectInputError([&] { Atoll::io::writePng("/tmp/x.png", 2, 3, rgb); }, "rgb", "18");
  expectIoError([&] { Atoll::io::writePng(kUnwritable + ".png", 2, 2, rgb); }, kUnwritable + ".png");
}

TEST(ShadedRelief, FlatLandIsRegionColourNorthUp) {
  const GridGeometry g = geometry(4, 3, {0, 0}, {2.0, 3.0});
  Grid<float> h(g, 5.0f);
  Grid<uint8_t> regions(g, 0);
  for (int i = 0; i < g.nx; ++i) regions(i, g.ny - 1) = 1;  // north row
  regions(0, 0) = 2;                                        // south-west corner
  const std::vector<std::array<uint8_t, 3>> colours{{10, 20, 30}, {200, 100, 50}, {0, 255, 0}};
  const auto rgb = Atoll::io::shadedRelief(h, regions, colours, 0.0);
  ASSERT_EQ(rgb.size(), 4u * 3u * 3u);
  // Row 0 (north) is region 1; flat ground has shade exactly 1.
  for (int x = 0; x < 4; ++x) {
    EXPECT_EQ(rgb[x * 3 + 0], 200);
    EXPECT_EQ(rgb[x * 3 + 1], 100);
    EXPECT_EQ(rgb[x * 3 + 2], 50);
  }
  // Bottom-left pixel (last row, column 0) is the south-west sample.
  const std::size_t sw = (2 * 4 + 0) * 3;
  EXPECT_EQ(rgb[sw + 0], 0);
  EXPECT_EQ(rgb[sw + 1], 255);
  EXPECT_EQ(rgb[sw + 2], 0);
  EXPECT_EQ(rgb[(1 * 4 + 2) * 3 + 0], 10);
}

TEST(ShadedRelief, SunFromNorthWestAndDarkerWhenDeeper) {
  const GridGeometry g = geometry(32, 32, {0, 0}, {1.0, 1.0});
  const std::vector<std::array<uint8_t, 3>> grey{{128, 128, 128}};
  Grid<uint8_t> regions(g, 0);
  // A slope rising towards the south-east faces the north-west sun; its mirror faces away.
  Grid<float> facing(g), away(g);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      facing(i, j) = 0.5f * float(i) - 0.5f * float(j) + 100.f;
      away(i, j) = -0.5f * float(i) + 0.5f * float(j) + 100.f;
    }
  }
  const auto a = Atoll::io::shadedRelief(facing, regions, grey, 0.0);
  const auto b = Atoll::io::shadedRelief(away, regions, grey, 0.0);
  const std::size_t mid = (16 * 32 + 16) * 3;
  EXPECT_GT(a[mid], 128);
  EXPECT_LT(b[mid], 128);
  // Underwater: deeper is darker.
  Grid<float> shallow(g, -1.0f), deep(g, -30.0f);
  const auto s = Atoll::io::shadedRelief(shallow, regions, grey, 0.0);
  const auto d = Atoll::io::shadedRelief(deep, regions, grey, 0.0);
  const int sumS = s[mid] + s[mid + 1] + s[mid + 2], sumD = d[mid] + d[mid + 1] + d[mid + 2];
  EXPECT_LT(sumD, sumS);
  EXPECT_GT(s[mid + 2], s[mid]);  // tinted blue
}

TEST(ShadedRelief, DeterministicAcrossThreadCounts) {
  const GridGeometry g = geometry(97, 61, {0, 0}, {0.7, 1.3});
  Grid<float> h(g);
  Grid<uint8_t> regions(g);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      h(i, j) = float(10.0 * std::sin(i * 0.21) * std::cos(j * 0.17) - 2.0);
      regions(i, j) = uint8_t((i / 10 + j / 7) % 3);
    }
  }
  const std::vector<std::array<uint8_t, 3>> colours{{240, 220, 160}, {60, 160, 60}, {200, 90, 90}};
  std::vector<uint8_t> one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = Atoll::io::shadedRelief(h, regions, colours, 0.5);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = Atoll::io::shadedRelief(h, regions, colours, 0.5);
  }
  EXPECT_EQ(one, two);
}

TEST(ShadedRelief, BadInputs) {
  const GridGeometry g = geometry(4, 4);
  Grid<float> h(g, 1.0f);
  Grid<uint8_t> r(g, 0), small(geometry(3, 4), 0);
  const std::vector<std::array<uint8_t, 3>> colours{{1, 2, 3}};
  expectInputError([&] { Atoll::io::shadedRelief(h, small, colours, 0.0); }, "regions", "3 x 4");
  expectInputError([&] { Atoll::io::shadedRelief(Grid<float>(), Grid<uint8_t>(), colours, 0.0); }, "height", "empty");
  Grid<float> nan = h;
  nan(2, 1) = std::numeric_limits<float>::quiet_NaN();
  expectInputError([&] { Atoll::io::shadedRelief(nan, r, colours, 0.0); }, "height", "(2, 1)");
  Grid<uint8_t> bad = r;
  bad(3, 3) = 7;
  expectInputError([&] { Atoll::io::shadedRelief(h, bad, colours, 0.0); }, "regions", "region id 7");
  expectInputError([&] { Atoll::io::shadedRelief(h, r, colours, std::nan("")); }, "waterLevel", "finite");
}

// ============================================================================================ PLY

TEST(Ply, RoundTripQuadsWithProperties) {
  TempDir dir;
  Atoll::io::PlyMesh m;
  m.positions = {0, 0, 0, 1, 0, 0.5f, 1, 1, -2, 0, 1, 3, 2, 0, 1, 2, 1, 1};
  m.faceIndices = {0, 1, 2, 3, 1, 4, 5, 2};
  m.verticesPerFace = 4;
  m.floatProperties = {{"exposure", {0.f, 0.25f, 0.5f, 0.75f, 1.f, -1e30f}}, {"depth", {1, 2, 3, 4, 5, 6}}};
  m.ucharProperties = {{"region", {0, 1, 2, 3, 254, 255}}};
  m.uintProperties = {{"id", {0, 1, 70000, 0xFFFFFFFFu, 5, 6}}};
  const std::string path = dir.file("a.ply");
  Atoll::io::writePly(path, m);

  // Independent check of the layout: header text, then 6 vertices of 3+2 floats, 1 uchar,
  // 1 uint (25 bytes), then 2 faces of 1 + 4*4 bytes.
  const std::string bytes = readBytes(path);
  ASSERT_EQ(bytes.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  const std::size_t body = bytes.find("end_header\n") + 11;
  EXPECT_NE(bytes.find("property list uchar uint vertex_indices\n"), std::string::npos);
  EXPECT_NE(bytes.find("property uchar region\n"), std::string::npos);
  EXPECT_EQ(bytes.size(), body + 6 * 25 + 2 * 17);
  EXPECT_EQ(std::bit_cast<float>(le32(bytes, body + 25 + 8)), 0.5f);  // z of vertex 1
  EXPECT_EQ(uint8_t(bytes[body + 6 * 25]), 4);                        // first face count
  EXPECT_EQ(le32(bytes, body + 6 * 25 + 1 + 4 * 3), 3u);              // its last index

  const Atoll::io::PlyMesh r = Atoll::io::readPly(path);
  EXPECT_TRUE(bitEqual(r.positions, m.positions));
  EXPECT_EQ(r.faceIndices, m.faceIndices);
  EXPECT_EQ(r.verticesPerFace, 4);
  ASSERT_EQ(r.floatProperties.size(), 2u);
  EXPECT_EQ(r.floatProperties[0].first, "exposure");
  EXPECT_TRUE(bitEqual(r.floatProperties[0].second, m.floatProperties[0].second));
  EXPECT_EQ(r.floatProperties[1].first, "depth");
  EXPECT_EQ(r.ucharProperties, m.ucharProperties);
  EXPECT_EQ(r.uintProperties, m.uintProperties);
}

TEST(Ply, RoundTripTriangleMeshOfHeightField) {
  TempDir dir;
  Grid<float> h(geometry(6, 4, {10, 20}, {0.5, 0.5}));
  for (std::size_t k = 0; k < h.size(); ++k) h.values()[k] = float(k) * 0.1f;
  const auto tri = Atoll::mesh::heightFieldMesh(h);
  Atoll::io::PlyMesh m;
  m.positions = tri.positions;
  m.faceIndices = tri.triangles;
  m.verticesPerFace = 3;
  Atoll::io::writePly(dir.file("t.ply"), m);
  const auto r = Atoll::io::readPly(dir.file("t.ply"));
  EXPECT_EQ(r.verticesPerFace, 3);
  EXPECT_TRUE(bitEqual(r.positions, m.positions));
  EXPECT_EQ(r.faceIndices, m.faceIndices);
}

TEST(Ply, BadInputsAndPaths) {
  Atoll::io::PlyMesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  m.faceIndices = {0, 1, 2};
  m.verticesPerFace = 3;
  auto bad = m;
  bad.positions.push_back(1);
  expectInputError([&] { Atoll::io::writePly("/tmp/x.ply", bad); }, "positions", "10");
  bad = m;
  bad.verticesPerFace = 5;
  expectInputError([&] { Atoll::io::writePly("/tmp/x.ply", bad); }, "verticesPerFace", "5");
  bad = m;
  bad.faceIndices = {0, 1, 3};
  expectInputError([&] { Atoll::io::writePly("/tmp/x.ply", bad); }, "faceIndices", "index 3");
  bad = m;
  bad.faceIndices = {0, 1};
  expectInputError([&] { Atoll::io::writePly("/tmp/x.ply", bad); }, "faceIndices", "multiple of 3");
  bad = m;
  bad.floatProperties = {{"u", {1, 2}}};
  expectInputError([&] { Atoll::io::writePly("/tmp/x.ply", bad); }, "floatProperties[0]", "2 values for 3");
  bad = m;
  bad.ucharProperties = {{"has space", {1, 2, 3}}};
  expectInputError([&] { Atoll::io::writePly("/tmp/x.ply", bad); }, "ucharProperties[0]", "has space");
  bad = m;
  bad.floatProperties = {{"x", {1, 2, 3}}};
  expectInputError([&] { Atoll::io::writePly("/tmp/x.ply", bad); }, "floatProperties[0]", "duplicate");
  bad = m;
  bad.positions[4] = std::numeric_limits<float>::quiet_NaN();
  expectInputError([&] { Atoll::io::writePly("/tmp/x.ply", bad); }, "positions", "vertex 1");
  expectIoError([&] { Atoll::io::writePly(kUnwritable + ".ply", m); }, kUnwritable + ".ply");
  expectIoError([&] { Atoll::io::readPly("/nonexistent_atoll.ply"); }, "/nonexistent_atoll.ply");
}

// ============================================================================================ mesh

TEST(HeightFieldMesh, FlatFieldCountsPositionsAndUpwardNormals) {
  const GridGeometry g = geometry(7, 5, {-3.0, 2.0}, {0.5, 1.5});
  Grid<float> h(g, 4.25f);
  const auto m = Atoll::mesh::heightFieldMesh(h);
  ASSERT_EQ(m.positions.size(), 3u * 7u * 5u);
  ASSERT_EQ(m.triangles.size(), 3u * 2u * 6u * 4u);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const std::size_t v = std::size_t(j) * g.nx + i;
      EXPECT_FLOAT_EQ(m.positions[3 * v], float(-3.0 + 0.5 * i));
      EXPECT_FLOAT_EQ(m.positions[3 * v + 1], float(2.0 + 1.5 * j));
      EXPECT_EQ(m.positions[3 * v + 2], 4.25f);
    }
  }
  for (std::size_t t = 0; t < m.triangles.size(); t += 3) {
    const float* a = &m.positions[3 * m.triangles[t]];
    const float* b = &m.positions[3 * m.triangles[t + 1]];
    const float* c = &m.positions[3 * m.triangles[t + 2]];
    const double ux = b[0] - a[0], uy = b[1] - a[1], vx = c[0] - a[0], vy = c[1] - a[1];
    const double nz = ux * vy - uy * vx;
    EXPECT_NEAR(nz, 0.75, 1e-6);  // +Z; twice the triangle area = cell area 0.5 * 1.5
    EXPECT_GT(nz, 0.0);
  }
}

TEST(HeightFieldMesh, SlopedFieldNormalsPointUp) {
  Grid<float> h(geometry(5, 6, {0, 0}, {1, 1}));
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 5; ++i) h(i, j) = float(3 * i - 7 * j + (i * j) % 3);
  const auto m = Atoll::mesh::heightFieldMesh(h);
  for (std::size_t t = 0; t < m.triangles.size(); t += 3) {
    const float* a = &m.positions[3 * m.triangles[t]];
    const float* b = &m.positions[3 * m.triangles[t + 1]];
    const float* c = &m.positions[3 * m.triangles[t + 2]];
    EXPECT_GT((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]), 0.0f);
  }
}

TEST(HeightFieldMesh, QuadsAreCounterClockwiseFromAbove) {
  const auto q = Atoll::mesh::heightFieldQuads(3, 2);
  EXPECT_EQ(q, (std::vector<uint32_t>{0, 1, 4, 3, 1, 2, 5, 4}));
  EXPECT_TRUE(Atoll::mesh::heightFieldQuads(1, 5).empty());
  expectInputError([] { Atoll::mesh::heightFieldQuads(0, 5); }, "nx, ny", "0 x 5");
}

TEST(HeightFieldMesh, BadInputs) {
  expectInputError([] { Atoll::mesh::heightFieldMesh(Grid<float>()); }, "height", "empty");
  Grid<float> h(geometry(3, 3), 0.0f);
  h(1, 2) = std::numeric_limits<float>::infinity();
  expectInputError([&] { Atoll::mesh::heightFieldMesh(h); }, "height", "(1, 2)");
}

// ============================================================================================ VDB

TEST(Vdb, FlatFieldBoxAndVoxelCount) {
  TempDir dir;
  const double x0 = -10.0, y0 = 5.0, cell = 0.5, h = 3.3, b = -6.1, vs = 0.25;
  const GridGeometry g = geometry(81, 61, {x0, y0}, {cell, cell});  // 40 m x 30 m
  const double x1 = x0 + 80 * cell, y1 = y0 + 60 * cell;
  Grid<float> height(g, float(h));
  const std::string path = dir.file("flat.vdb");
  Atoll::io::writeHeightFieldVdb(path, height, vs, b);
  const Atoll::io::VdbSummary s = Atoll::io::readVdbSummary(path);
  ASSERT_EQ(s.grids.size(), 1u);
  const auto& d = s.grids[0];
  EXPECT_EQ(d.name, "density");
  EXPECT_EQ(d.type, "float");
  EXPECT_DOUBLE_EQ(d.voxelSize, vs);
  EXPECT_EQ(d.compression.find("blosc"), std::string::npos) << d.compression;
  EXPECT_NE(d.compression.find("zip"), std::string::npos) << d.compression;
  EXPECT_NEAR(d.worldMin[0], x0, vs);
  EXPECT_NEAR(d.worldMax[0], x1, vs);
  EXPECT_NEAR(d.worldMin[1], y0, vs);
  EXPECT_NEAR(d.worldMax[1], y1, vs);
  EXPECT_NEAR(d.worldMin[2], b, vs);
  EXPECT_NEAR(d.worldMax[2], h, vs);
  const double expected = (x1 - x0) * (y1 - y0) * (h - b) / (vs * vs * vs);
  EXPECT_NEAR(double(d.activeVoxelCount), expected, 0.05 * expected);
}

TEST(Vdb, LargeDeepBlockUsesTilesAndCountsMatch) {
  TempDir dir;
  // 100 m x 60 m at 1 m voxels, 50 m deep: most of it is constant interior tiles.
  const GridGeometry g = geometry(101, 61, {0, 0}, {1, 1});
  Grid<float> height(g, 20.0f);
  const std::string path = dir.file("deep.vdb");
  Atoll::io::writeHeightFieldVdb(path, height, 1.0, -30.0);
  const auto s = Atoll::io::readVdbSummary(path);
  ASSERT_EQ(s.grids.size(), 1u);
  // Columns 0..100 x 0..60; voxel centres -30..20 with the two end voxels half inside.
  EXPECT_EQ(s.grids[0].activeVoxelCount, uint64_t(101) * 61 * 51);
  EXPECT_DOUBLE_EQ(s.grids[0].worldMin[2], -30.5);
  EXPECT_DOUBLE_EQ(s.grids[0].worldMax[2], 20.5);
  EXPECT_DOUBLE_EQ(s.grids[0].worldMin[0], -0.5);
  EXPECT_DOUBLE_EQ(s.grids[0].worldMax[0], 100.5);
}

TEST(Vdb, SlopedFieldIsDeterministic) {
  TempDir dir;
  const GridGeometry g = geometry(64, 48, {3.0, -2.0}, {0.75, 0.75});
  Grid<float> height(g);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) height(i, j) = float(4.0 * std::sin(i * 0.2) + 0.1 * j);
  Atoll::io::writeHeightFieldVdb(dir.file("a.vdb"), height, 0.3, -5.0);
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    Atoll::io::writeHeightFieldVdb(dir.file("b.vdb"), height, 0.3, -5.0);
  }
  const auto a = Atoll::io::readVdbSummary(dir.file("a.vdb"));
  const auto b = Atoll::io::readVdbSummary(dir.file("b.vdb"));
  EXPECT_EQ(a.grids[0].activeVoxelCount, b.grids[0].activeVoxelCount);
  EXPECT_GT(a.grids[0].activeVoxelCount, 0u);
  EXPECT_EQ(readBytes(dir.file("a.vdb")).size(), readBytes(dir.file("b.vdb")).size());
}

TEST(Vdb, BadInputsAndPaths) {
  Grid<float> h(geometry(4, 4), 1.0f);
  expectInputError([&] { Atoll::io::writeHeightFieldVdb("/tmp/x.vdb", h, 0.0, -1.0); }, "voxelSize", "0");
  expectInputError([&] { Atoll::io::writeHeightFieldVdb("/tmp/x.vdb", h, 1.0, std::nan("")); }, "bottom", "finite");
  expectInputError([&] { Atoll::io::writeHeightFieldVdb("/tmp/x.vdb", Grid<float>(), 1.0, 0.0); }, "height", "empty");
  Grid<float> nan = h;
  nan(3, 0) = std::numeric_limits<float>::quiet_NaN();
  expectInputError([&] { Atoll::io::writeHeightFieldVdb("/tmp/x.vdb", nan, 1.0, 0.0); }, "height", "(3, 0)");
  expectIoError([&] { Atoll::io::writeHeightFieldVdb(kUnwritable + ".vdb", h, 1.0, -1.0); }, kUnwritable + ".vdb");
  expectIoError([&] { Atoll::io::readVdbSummary("/nonexistent_atoll.vdb"); }, "/nonexistent_atoll.vdb");
}
