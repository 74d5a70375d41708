// Damaged and hostile VDB files are refused with IoError (or read), never crash, leak or
// allocate what they claim; failed writes of PLY and VDB files are IoErrors naming the path.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>

#include "TempDir.h"
#include "atoll/core/Error.h"
#include "atoll/core/Grid.h"
#include "atoll/core/Grid3.h"
#include "atoll/io/Ply.h"
#include "atoll/io/Vdb.h"

namespace {

using Atoll::Grid;
using Atoll::Grid3;
using Atoll::Grid3Geometry;
using Atoll::GridGeometry;
using Atoll::InputError;
using Atoll::IoError;
using Atoll::Vec3;
using Atoll::testing::TempDir;

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

void dump(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

Grid3Geometry box(int nx, int ny, int nz, double vs) {
  Grid3Geometry g;
  g.nx = nx;
  g.ny = ny;
  g.nz = nz;
  g.voxelSize = vs;
  g.origin = Vec3(-1.0, 2.0, 0.5);
  return g;
}

/// A flow file: "vel" (every voxel active, varying) in one file, "density" in another.
struct Files {
  std::string vel, density;
};

Files writeSeeds(const TempDir& dir) {
  Grid3<Vec3> v(box(6, 5, 4, 0.5));
  for (std::size_t i = 0; i < v.size(); ++i) v.values()[i] = Vec3(0.1 * double(i), -1.0, 0.25 * double(i % 7));
  Grid3<float> d(box(9, 9, 9, 1.0), 0.0f);
  for (std::size_t i = 0; i < d.size(); ++i) d.values()[i] = (i % 3 == 0) ? 0.0f : float(i % 11) / 10.0f;
  Files f{dir.file("vel.vdb"), dir.file("density.vdb")};
  Atoll::io::writeVectorVdb(f.vel, "vel", v);
  Atoll::io::writeDensityVdb(f.density, {{"density", &d}});
  return f;
}

/// Reads `path` as the reader named `which` expects; returns "" on success, else the IoError text.
std::string readOutcome(const std::string& path, bool vector) {
  try {
    if (vector)
      (void)Atoll::io::readVdbVectorGrid(path, "vel");
    else
      (void)Atoll::io::readVdbFloatGrid(path, "density");
    return "";
  } catch (const IoError& e) {
    return e.what();
  }
}

}  // namespace

TEST(VdbRobustness, SeedsReadBack) {
  TempDir dir;
  const Files f = writeSeeds(dir);
  const Grid3<Vec3> v = Atoll::io::readVdbVectorGrid(f.vel, "vel");
  EXPECT_EQ(v.geometry().nx, 6);
  EXPECT_EQ(v.geometry().nz, 4);
  EXPECT_NEAR(v.values()[13].x, 1.3, 1e-6);
  const Grid3<float> d = Atoll::io::readVdbFloatGrid(f.density, "density");
  EXPECT_GT(d.size(), 0u);
}

// The seeds of tests/fuzz/corpus/vdb (tests/fuzz/make_vdb_seed.cpp) read back through the checked
// reader: ZIP, active-mask-only, double precision and half-float storage.
TEST(VdbRobustness, SeedStorageVariantsReadBack) {
  struct Seed {
    const char* file;
    int velN, densityN;
    double velVs, densityVs, tolerance;
    Vec3 vel;
    double density;
  };
  const Seed seeds[] = {
      {"vel_density_zip.vdb", 5, 6, 0.5, 0.5, 1e-6, Vec3(1.0, -0.5, 0.25), 1.0},
      {"vel_density_double.vdb", 3, 3, 1.0, 1.0, 1e-6, Vec3(0.0, 2.0, -1.0), 0.5},
      {"vel_density_half.vdb", 9, 9, 0.25, 0.25, 2e-3, Vec3(0.5, 0.5, 0.5), 0.75},
  };
  for (const Seed& s : seeds) {
    SCOPED_TRACE(s.file);
    const std::string path = std::string(ATOLL_SOURCE_DIR) + "/tests/fuzz/corpus/vdb/" + s.file;
    const Grid3<Vec3> v = Atoll::io::readVdbVectorGrid(path, "vel");
    ASSERT_EQ(v.geometry().nx, s.velN);
    ASSERT_EQ(v.geometry().ny, s.velN);
    ASSERT_EQ(v.geometry().nz, s.velN);
    EXPECT_NEAR(v.geometry().voxelSize, s.velVs, 1e-12);
    EXPECT_NEAR(v.geometry().origin.x, -1.0, 1e-12);
    EXPECT_NEAR(v.geometry().origin.z, 0.5, 1e-12);
    for (int k = 0; k < s.velN; ++k)
      for (int j = 0; j < s.velN; ++j)
        for (int i = 0; i < s.velN; ++i) {
          const double f = double(1 + i + 2 * j + 3 * k) / double(6 * s.velN);
          const Vec3 got = v.values()[v.geometry().index(i, j, k)];
          EXPECT_NEAR(got.x, s.vel.x * f, s.tolerance * (1 + std::abs(s.vel.x)));
          EXPECT_NEAR(got.y, s.vel.y * f, s.tolerance * (1 + std::abs(s.vel.y)));
          EXPECT_NEAR(got.z, s.vel.z * f, s.tolerance * (1 + std::abs(s.vel.z)));
        }
    const Grid3<float> d = Atoll::io::readVdbFloatGrid(path, "density");
    ASSERT_EQ(d.geometry().nx, s.densityN);
    EXPECT_NEAR(d.geometry().voxelSize, s.densityVs, 1e-12);
    const int n = s.densityN;
    EXPECT_NEAR(d.values()[d.geometry().index(n - 1, n - 1, n - 1)], s.density * (1 + 6.0 * (n - 1)) / (6.0 * n), s.tolerance);
  }
}

TEST(VdbRobustness, TruncatedFilesAreRefusedWithIoErrorNamingThePath) {
  TempDir dir;
  const Files f = writeSeeds(dir);
  for (const bool vector : {true, false}) {
    const std::string bytes = slurp(vector ? f.vel : f.density);
    ASSERT_GT(bytes.size(), 100u);
    const std::string cut = dir.file("cut.vdb");
    for (std::size_t len = 0; len < bytes.size(); len += (len < 200 ? 1 : 7)) {
      dump(cut, bytes.substr(0, len));
      const std::string why = readOutcome(cut, vector);
      ASSERT_FALSE(why.empty()) << "a file cut to " << len << " of " << bytes.size() << " bytes was read";
      EXPECT_NE(why.find(cut), std::string::npos) << why;
    }
    dump(cut, bytes.substr(0, bytes.size() - 1));
    EXPECT_NE(readOutcome(cut, vector).find("truncated"), std::string::npos) << readOutcome(cut, vector);
  }
}

TEST(VdbRobustness, BitFlippedFilesAreRefusedOrReadWithoutCrashing) {
  TempDir dir;
  const Files f = writeSeeds(dir);
  for (const bool vector : {true, false}) {
    const std::string bytes = slurp(vector ? f.vel : f.density);
    const std::string flipped = dir.file("flipped.vdb");
    int refused = 0;
    for (std::size_t at = 0; at < bytes.size(); ++at) {
      std::string b = bytes;
      b[at] = static_cast<char>(b[at] ^ (1 << (at % 8)));
      dump(flipped, b);
      try {
        if (!readOutcome(flipped, vector).empty()) ++refused;
      } catch (const InputError&) {
        ++refused;  // e.g. a flipped coordinate makes the dense box too large
      }
    }
    EXPECT_GT(refused, 0);
  }
}

TEST(VdbRobustness, HugeClaimIsRefusedBeforeTheDenseCopy) {
  TempDir dir;
  // A tall column of tiles: a small file whose active box spans 64 x 64 x 20001 voxels.
  GridGeometry g;
  g.nx = g.ny = 64;
  Grid<float> h(g, 20000.0f);
  const std::string path = dir.file("tall.vdb");
  Atoll::io::writeHeightFieldVdb(path, h, 1.0, 0.0);
  EXPECT_LT(std::filesystem::file_size(path), 8u << 20);
  try {
    (void)Atoll::io::readVdbFloatGrid(path, "density");
    ADD_FAILURE() << "a 64 x 64 x 20001 grid was read densely";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("VDB grid 'density' of '" + path + "' spans 64x64x20001 voxels"), std::string::npos) << what;
    EXPECT_NE(what.find("at most 33554432 can be read densely"), std::string::npos) << what;
  }
}

TEST(PlyVdbWrites, WritingToADirectoryIsAnIoErrorNamingThePath) {
  TempDir dir;
  const std::string target = dir.file("a_directory");
  std::filesystem::create_directories(target);
  auto expectIo = [&](const std::function<void()>& write, const char* kind) {
    try {
      write();
      ADD_FAILURE() << kind << ": no IoError";
    } catch (const IoError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(target), std::string::npos) << what;
      EXPECT_NE(what.find(kind), std::string::npos) << what;
      EXPECT_NE(what.find("directory"), std::string::npos) << what;  // strerror(EISDIR)
    }
  };
  Atoll::io::PlyMesh mesh;
  mesh.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  mesh.faceIndices = {0, 1, 2};
  expectIo([&] { Atoll::io::writePly(target, mesh); }, "PLY");
  Grid3<float> d(box(2, 2, 2, 1.0), 0.5f);
  expectIo([&] { Atoll::io::writeDensityVdb(target, {{"density", &d}}); }, "VDB");
  Grid3<Vec3> v(box(2, 2, 2, 1.0), Vec3(1.0));
  expectIo([&] { Atoll::io::writeVectorVdb(target, "vel", v); }, "VDB");
  GridGeometry g;
  g.nx = g.ny = 4;
  Grid<float> h(g, 2.0f);
  expectIo([&] { Atoll::io::writeHeightFieldVdb(target, h, 1.0, 0.0); }, "VDB");
}

TEST(PlyVdbWrites, AFullDiskIsAnIoError) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  auto expectFull = [](const std::function<void()>& write) {
    try {
      write();
      ADD_FAILURE() << "no IoError writing to /dev/full";
    } catch (const IoError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("/dev/full"), std::string::npos) << what;
      EXPECT_NE(what.find("No space left"), std::string::npos) << what;
    }
  };
  Atoll::io::PlyMesh mesh;
  mesh.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  mesh.faceIndices = {0, 1, 2};
  expectFull([&] { Atoll::io::writePly("/dev/full", mesh); });
  Grid3<float> d(box(3, 3, 3, 1.0), 0.5f);
  expectFull([&] { Atoll::io::writeDensityVdb("/dev/full", {{"density", &d}}); });
}

// Blender's and Houdini's caches are often Blosc-compressed: their chunks are checked by their
// headers and read (a seed written by OpenVDB with COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK:
// vel(i, j, k) = (0.1 i, -1, 0.25 k) on 12 x 10 x 6 voxels of 0.5 m from the origin).
TEST(VdbRobustness, BloscCompressedFlowsReadBack) {
  const std::string path = std::string(ATOLL_SOURCE_DIR) + "/tests/fuzz/corpus/vdb/vel_blosc.vdb";
  const Grid3<Vec3> v = Atoll::io::readVdbVectorGrid(path, "vel");
  ASSERT_EQ(v.geometry().nx, 12);
  ASSERT_EQ(v.geometry().ny, 10);
  ASSERT_EQ(v.geometry().nz, 6);
  EXPECT_NEAR(v.geometry().voxelSize, 0.5, 1e-12);
  for (int k = 0; k < 6; ++k)
    for (int j = 0; j < 10; ++j)
      for (int i = 0; i < 12; ++i) {
        const Vec3 got = v.values()[v.geometry().index(i, j, k)];
        EXPECT_NEAR(got.x, 0.1 * i, 1e-6);
        EXPECT_NEAR(got.y, -1.0, 1e-6);
        EXPECT_NEAR(got.z, 0.25 * k, 1e-6);
      }
  // Truncated anywhere, or a chunk header that lies, it is refused cleanly.
  TempDir dir;
  const std::string bytes = slurp(path);
  for (std::size_t cut : {bytes.size() / 3, bytes.size() / 2, bytes.size() - 9}) {
    dump(dir.file("cut.vdb"), bytes.substr(0, cut));
    EXPECT_NE(readOutcome(dir.file("cut.vdb"), true), "") << cut;
  }
}
