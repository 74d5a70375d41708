/// @file test_terrain_representations.cpp
/// @brief Tests of the grid terrains particles erode (height field, layered stacks, density and
/// binary voxels) and of their files, against independent truths: conservation of matter,
/// the closed-form kernels of eq. 5.11 / 5.15, analytic planes and slopes, and round trips.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "TempDir.h"
#include "atoll/core/BallVolume.h"
#include "atoll/core/Error.h"
#include "atoll/core/Grid.h"
#include "atoll/core/Grid3.h"
#include "atoll/io/Exr.h"
#include "atoll/io/Vdb.h"
#include "atoll/io/VoxelFiles.h"
#include "atoll/terrain/BinaryVoxels.h"
#include "atoll/terrain/DensityVoxels.h"
#include "atoll/terrain/HeightFieldTerrain.h"
#include "atoll/terrain/LayeredTerrain.h"

namespace fs = std::filesystem;
using Atoll::Box3;
using Atoll::Grid;
using Atoll::Grid3;
using Atoll::Grid3Geometry;
using Atoll::GridGeometry;
using Atoll::InputError;
using Atoll::IoError;
using Atoll::Vec3;
using namespace Atoll::terrain;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

using TempDir = Atoll::testing::TempDir;

/// Expects `f` to throw InputError whose field and message contain the given texts.
void expectInputError(const std::function<void()>& f, const std::string& field, const std::string& text) {
  try {
    f();
    ADD_FAILURE() << "no InputError (wanted field '" << field << "')";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.field()).find(field), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

double angleDeg(const Vec3& a, const Vec3& b) {
  const double c = glm::dot(a, b) / std::sqrt(glm::dot(a, a) * glm::dot(b, b));
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / std::numbers::pi;
}

/// A height grid of nx x ny samples, `cell` metres apart from `origin`, with h = f(x, y).
Grid<float> heightGrid(int nx, int ny, double cell, Atoll::Vec2 origin, const std::function<double(double, double)>& f) {
  GridGeometry g;
  g.nx = nx;
  g.ny = ny;
  g.cellSize = {cell, cell};
  g.origin = origin;
  Grid<float> h(g);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const auto p = g.position(i, j);
      h(i, j) = static_cast<float>(f(p.x, p.y));
    }
  }
  return h;
}

Grid<float> hills() {
  return heightGrid(64, 48, 0.5, {-3.0, 2.0},
                    [](double x, double y) { return 10.0 + std::sin(0.3 * x) + 0.5 * std::cos(0.2 * y); });
}

Grid3Geometry voxelGeometry(int nx, int ny, int nz, double vs, Vec3 origin = Vec3(0.0)) {
  Grid3Geometry g;
  g.nx = nx;
  g.ny = ny;
  g.nz = nz;
  g.voxelSize = vs;
  g.origin = origin;
  return g;
}

/// Density voxels filled below world height `top` (partial voxel on top, exact coverage).
Grid3<float> slab(const Grid3Geometry& g, double top) {
  Grid3<float> d(g, 0.0f);
  for (int k = 0; k < g.nz; ++k) {
    const double zc = g.position(0, 0, k).z;
    const double f = std::clamp((top - (zc - 0.5 * g.voxelSize)) / g.voxelSize, 0.0, 1.0);
    for (int j = 0; j < g.ny; ++j) {
      for (int i = 0; i < g.nx; ++i) d(i, j, k) = static_cast<float>(f);
    }
  }
  return d;
}

/// Occupancy: voxels whose centres satisfy pred.
Grid3<std::uint8_t> occupancy(const Grid3Geometry& g, const std::function<bool(const Vec3&)>& pred) {
  Grid3<std::uint8_t> o(g, 0);
  for (int k = 0; k < g.nz; ++k) {
    for (int j = 0; j < g.ny; ++j) {
      for (int i = 0; i < g.nx; ++i) o(i, j, k) = pred(g.position(i, j, k)) ? 1 : 0;
    }
  }
  return o;
}

/// A two-layer terrain over a flat base at 0: bedrock (hardness 3) then sand (0.5); sediment id 2.
LayeredTerrain twoLayers(double rock = 5.0, double sand = 1.0) {
  const Grid<float> base = heightGrid(40, 40, 0.5, {0.0, 0.0}, [](double, double) { return 0.0; });
  Grid<float> r(base.geometry(), static_cast<float>(rock)), s(base.geometry(), static_cast<float>(sand));
  std::vector<Material> materials{{"bedrock", 3.0}, {"sand", 0.5}, {"sediment", 0.3}};
  return LayeredTerrain(base, materials, {{0, r}, {1, s}}, 2);
}

/// A fixed list of pseudo-random segments over a box (a simple LCG, deterministic).
std::vector<std::pair<Vec3, Vec3>> segments(const Box3& box, int n) {
  std::vector<std::pair<Vec3, Vec3>> out;
  std::uint64_t s = 12345;
  auto next = [&] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return double(s >> 11) / double(1ull << 53);
  };
  const Vec3 size = box.size();
  for (int i = 0; i < n; ++i) {
    const Vec3 a = box.min + Vec3(next(), next(), 0.6 + 0.4 * next()) * size;
    const Vec3 b = a + Vec3(next() - 0.5, next() - 0.5, -next()) * Vec3(0.3 * size.x, 0.3 * size.y, size.z);
    out.emplace_back(a, b);
  }
  return out;
}

/// Intersect results of all segments, computed by `threads` threads splitting the list.
std::vector<std::optional<GroundHit>> intersectAll(const ErodibleTerrain& t, const std::vector<std::pair<Vec3, Vec3>>& s,
                                                   int threads) {
  std::vector<std::optional<GroundHit>> out(s.size());
  std::vector<std::thread> pool;
  for (int w = 0; w < threads; ++w) {
    pool.emplace_back([&, w] {
      for (std::size_t i = w; i < s.size(); i += threads) out[i] = t.intersect(s[i].first, s[i].second);
    });
  }
  for (auto& th : pool) th.join();
  return out;
}

void expectSameHits(const std::vector<std::optional<GroundHit>>& a, const std::vector<std::optional<GroundHit>>& b) {
  ASSERT_EQ(a.size(), b.size());
  int hits = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].has_value(), b[i].has_value()) << i;
    if (!a[i]) continue;
    ++hits;
    EXPECT_EQ(a[i]->point, b[i]->point) << i;
    EXPECT_EQ(a[i]->normal, b[i]->normal) << i;
    EXPECT_EQ(a[i]->t, b[i]->t) << i;
  }
  EXPECT_GT(hits, 10);
}

}  // namespace

// =============================================================================================
// Height field

TEST(HeightFieldTerrain, DepositThenRemoveChangesMatterByExactlyQ) {
  HeightFieldTerrain t(hills());
  const Vec3 c(5.1, 10.3, 10.0);
  const double v0 = t.matterVolume();
  const double added = t.applyChange(c, 2.3, 1.7);
  const double v1 = t.matterVolume();
  EXPECT_NEAR(added, 1.7, 1e-4);           // float heights
  EXPECT_NEAR(v1 - v0, added, 1e-9 * v0);  // what is returned is what happened
  const double removed = t.applyChange(c, 1.1, -0.9);
  EXPECT_NEAR(removed, -0.9, 1e-4);
  EXPECT_NEAR(t.matterVolume() - v1, removed, 1e-9 * v0);
  // Accumulators: metres per sample; their sums times the cell area give the volumes.
  double ero = 0, dep = 0;
  for (float e : t.erosion().values()) {
    ero += e;
    EXPECT_GE(e, 0.0f);
  }
  for (float d : t.deposition().values()) {
    dep += d;
    EXPECT_GE(d, 0.0f);
  }
  EXPECT_NEAR(dep * t.cellArea(), 1.7, 1e-4);
  EXPECT_NEAR(ero * t.cellArea(), 0.9, 1e-4);
}

TEST(HeightFieldTerrain, ChangeStaysWithinRadiusAndFollowsHalfSphereShape) {
  const Grid<float> flat = heightGrid(41, 41, 1.0, {0.0, 0.0}, [](double, double) { return 0.0; });
  HeightFieldTerrain t(flat);
  const Vec3 c(20.3, 19.6, 0.0);
  const double r = 4.7, q = 3.0;
  t.applyChange(c, r, q);
  const GridGeometry& g = flat.geometry();
  double sumW = 0;
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const auto p = g.position(i, j);
      const double d = std::hypot(p.x - c.x, p.y - c.y);
      if (d < r) sumW += std::sqrt(r * r - d * d);
    }
  }
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const auto p = g.position(i, j);
      const double d = std::hypot(p.x - c.x, p.y - c.y);
      const double dh = t.heights()(i, j);
      if (d >= r) {
        EXPECT_EQ(dh, 0.0) << i << "," << j;
      } else {
        // Independent truth: eq. 5.11's shape, scaled so that the grid sum is q.
        EXPECT_NEAR(dh, q * std::sqrt(r * r - d * d) / sumW, 1e-6) << i << "," << j;
      }
    }
  }
  // Ratio between two samples, as eq. 5.11 says.
  const double d1 = std::hypot(20 - c.x, 19 - c.y), d2 = std::hypot(23 - c.x, 21 - c.y);
  EXPECT_NEAR(t.heights()(20, 19) / t.heights()(23, 21), std::sqrt(r * r - d1 * d1) / std::sqrt(r * r - d2 * d2), 1e-5);
  // The continuous eq. 5.11 is not normalised on the grid: its sum differs from q.
  const double continuousSum = q / (2.0 / 3.0 * std::numbers::pi * r * r * r) * sumW;
  EXPECT_GT(std::abs(continuousSum - q), 1e-3);
}

TEST(HeightFieldTerrain, RadiusBelowACellStillTouchesTheNearestSamples) {
  HeightFieldTerrain t(heightGrid(10, 10, 2.0, {0.0, 0.0}, [](double, double) { return 1.0; }));
  const double v0 = t.matterVolume();
  const double added = t.applyChange(Vec3(5.0, 7.0, 1.0), 0.3, 0.8);  // between samples (2,3),(3,3),(2,4),(3,4)
  EXPECT_NEAR(added, 0.8, 1e-5);                                      // float heights
  EXPECT_NEAR(t.matterVolume() - v0, added, 1e-12);
  int changed = 0;
  for (int j = 0; j < 10; ++j) {
    for (int i = 0; i < 10; ++i) {
      if (t.heights()(i, j) != 1.0f) {
        ++changed;
        EXPECT_TRUE((i == 2 || i == 3) && (j == 3 || j == 4)) << i << "," << j;
      }
    }
  }
  EXPECT_EQ(changed, 4);
  EXPECT_NEAR(t.heights()(2, 3) - 1.0, 0.8 / 4.0 / 4.0, 1e-6);  // a quarter of 0.8 m^3 over a 4 m^2 cell
}

TEST(HeightFieldTerrain, RemovalStopsAtTheFloorAndReportsWhatWasRemoved) {
  HeightFieldTerrain t(heightGrid(20, 20, 1.0, {0.0, 0.0}, [](double, double) { return 2.0; }), 1.5);
  EXPECT_EQ(t.floorHeight(), 1.5);
  const double v0 = t.matterVolume();
  EXPECT_NEAR(v0, 400 * 0.5, 1e-9);
  const Vec3 c(10.0, 10.0, 2.0);
  const double r = 2.5;
  int inside = 0;
  for (int j = 0; j < 20; ++j) {
    for (int i = 0; i < 20; ++i) inside += std::hypot(i - 10.0, j - 10.0) < r;
  }
  const double removed = t.applyChange(c, r, -1000.0);
  EXPECT_NEAR(removed, -0.5 * inside, 1e-9);  // every touched column emptied to the floor
  EXPECT_NEAR(t.matterVolume() - v0, removed, 1e-9);
  for (float h : t.heights().values()) EXPECT_GE(h, 1.5f);
  EXPECT_EQ(t.applyChange(c, r, -5.0), 0.0);  // nothing left there
}

TEST(HeightFieldTerrain, DefaultFloorHeadroomAndBounds) {
  HeightFieldTerrain t(heightGrid(11, 21, 0.5, {1.0, -2.0}, [](double x, double) { return x; }));
  EXPECT_EQ(t.floorHeight(), 0.0);  // lowest sample 1 - 1 m
  const Box3 b = t.bounds();
  EXPECT_EQ(b.min, Vec3(1.0, -2.0, 0.0));
  EXPECT_NEAR(b.max.x, 6.0, 1e-12);
  EXPECT_NEAR(b.max.y, 8.0, 1e-12);
  EXPECT_NEAR(b.max.z, 6.0 + std::hypot(5.0, 10.0), 1e-9);
  EXPECT_DOUBLE_EQ(t.contactVolume(0.5), Atoll::halfSphereVolume(0.5));  // a surface: ground on one side of a contact
  EXPECT_EQ(t.name(), "height field");
  EXPECT_TRUE(t.inside(Vec3(3.0, 0.0, 2.9)));
  EXPECT_FALSE(t.inside(Vec3(3.0, 0.0, 3.1)));
  EXPECT_EQ(t.hardness(Vec3(3.0, 0.0, 2.0)), 1.0);
}

TEST(HeightFieldTerrain, IntersectFlatGroundHitsTheSurfaceWithUpNormal) {
  HeightFieldTerrain t(heightGrid(32, 32, 0.5, {0.0, 0.0}, [](double, double) { return 3.0; }));
  const Vec3 a(2.2, 3.1, 9.0), b(7.7, 5.4, -1.0);
  const auto hit = t.intersect(a, b);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->point.z, 3.0, 1e-3 * 0.5);
  EXPECT_LE(hit->point.z, 3.0 + 1e-12);
  EXPECT_NEAR(hit->t, 0.6, 1e-4);
  const Vec3 onSegment = a + (b - a) * hit->t;
  EXPECT_NEAR(glm::length(onSegment - hit->point), 0.0, 1e-12);
  EXPECT_NEAR(angleDeg(hit->normal, Vec3(0, 0, 1)), 0.0, 1e-6);
  // Nearly horizontal segment skimming 1 cm above the ground: nothing.
  EXPECT_FALSE(t.intersect(Vec3(0.5, 0.5, 3.011), Vec3(15.0, 14.0, 3.01)));
  // Far above: nothing.
  EXPECT_FALSE(t.intersect(Vec3(1, 1, 20), Vec3(14, 13, 19)));
  // Outside the grid's rectangle there is no ground.
  EXPECT_FALSE(t.intersect(Vec3(-5, 1, 9), Vec3(-5, 1, -9)));
}

TEST(HeightFieldTerrain, IntersectSlopeGivesTiltedNormal) {
  HeightFieldTerrain t(heightGrid(40, 40, 0.5, {0.0, 0.0}, [](double x, double) { return x; }));
  const Vec3 expected = Vec3(-1.0, 0.0, 1.0) / std::sqrt(2.0);
  for (double x : {3.3, 7.05, 12.8}) {
    const auto hit = t.intersect(Vec3(x, 6.2, 30.0), Vec3(x, 6.2, -5.0));
    ASSERT_TRUE(hit) << x;
    EXPECT_NEAR(hit->point.z, x, 1e-4);
    EXPECT_LT(angleDeg(hit->normal, expected), 2.0) << x;
  }
  // A slanted segment along the slope direction, hitting from the open side.
  const auto hit = t.intersect(Vec3(2.0, 10.0, 12.0), Vec3(14.0, 10.0, 3.0));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->point.z, hit->point.x, 1e-3);
  EXPECT_LT(angleDeg(t.normal(Vec3(9.0, 9.0, 9.0)), expected), 2.0);
}

TEST(HeightFieldTerrain, BadInputsThrowNamingTheValue) {
  GridGeometry g;
  expectInputError([&] { HeightFieldTerrain t{Grid<float>(g)}; }, "height", "0 x 0");
  g.nx = 1;
  g.ny = 5;
  expectInputError([&] { HeightFieldTerrain t{Grid<float>(g)}; }, "height", "1 x 5");
  g.nx = 4;
  g.ny = 4;
  g.cellSize = {0.0, 1.0};
  expectInputError([&] { HeightFieldTerrain t{Grid<float>(g)}; }, "height.geometry.cellSize", "got (0, 1)");
  g.cellSize = {1.0, 1.0};
  Grid<float> bad(g, 1.0f);
  bad(2, 3) = std::numeric_limits<float>::quiet_NaN();
  expectInputError([&] { HeightFieldTerrain t{bad}; }, "height", "(2, 3)");
  expectInputError([&] { HeightFieldTerrain t(Grid<float>(g, 1.0f), 2.0); }, "floorHeight", "floor height 2 m");
  expectInputError([&] { HeightFieldTerrain t(Grid<float>(g, 1.0f), std::nullopt, -1.0); }, "headroom", "got -1");
  HeightFieldTerrain t(Grid<float>(g, 1.0f));
  expectInputError([&] { t.applyChange(Vec3(1, 1, 1), 0.0, 1.0); }, "radius", "got 0");
  expectInputError([&] { t.applyChange(Vec3(1, 1, 1), -2.0, 1.0); }, "radius", "got -2");
  expectInputError([&] { t.applyChange(Vec3(1, 1, 1), kNaN, 1.0); }, "radius", "nan");
  expectInputError([&] { t.applyChange(Vec3(1, kNaN, 1), 1.0, 1.0); }, "center", "nan");
  expectInputError([&] { t.applyChange(Vec3(1, 1, 1), 1.0, kNaN); }, "volume", "nan");
  EXPECT_EQ(t.applyChange(Vec3(1, 1, 1), 1.0, 0.0), 0.0);
  EXPECT_EQ(t.applyChange(Vec3(100, 100, 1), 1.0, 1.0), 0.0);  // nowhere near the grid
  EXPECT_FALSE(t.intersect(Vec3(kNaN, 1, 5), Vec3(1, 1, -5)));
}

// =============================================================================================
// Layered terrain

TEST(LayeredTerrain, RemovalEatsTheTopLayerFirstAndHardnessIsPerLayer) {
  LayeredTerrain t = twoLayers(5.0, 1.0);
  EXPECT_EQ(t.topMaterial(10, 10), 1);
  EXPECT_NEAR(t.surfaceHeight(5.0, 5.0), 6.0, 1e-6);
  EXPECT_EQ(t.hardness(Vec3(5.0, 5.0, 5.5)), 0.5);  // sand
  EXPECT_EQ(t.hardness(Vec3(5.0, 5.0, 2.0)), 3.0);  // bedrock
  EXPECT_EQ(t.hardness(Vec3(5.0, 5.0, 9.0)), 0.5);  // above: the exposed top layer
  const double v0 = t.matterVolume();
  EXPECT_NEAR(v0, 40 * 40 * 0.25 * 6.0, 1e-9);
  const double removed = t.applyChange(Vec3(5.0, 5.0, 6.0), 1.2, -0.2);
  EXPECT_NEAR(removed, -0.2, 1e-12);
  EXPECT_NEAR(t.matterVolume() - v0, -0.2, 1e-9);
  double sandLost = 0, rockLost = 0;
  for (int j = 0; j < 40; ++j) {
    for (int i = 0; i < 40; ++i) {
      sandLost += 1.0 - t.materialThickness(i, j, 1);
      rockLost += 5.0 - t.materialThickness(i, j, 0);
    }
  }
  EXPECT_NEAR(sandLost * t.cellArea(), 0.2, 1e-12);
  EXPECT_EQ(rockLost, 0.0);
  // Dig through the sand in the centre cell: bedrock shows and is harder.
  t.applyChange(Vec3(5.0, 5.0, 6.0), 0.6, -3.0);
  EXPECT_EQ(t.topMaterial(10, 10), 0);
  EXPECT_LT(t.materialThickness(10, 10, 0), 5.0);
  EXPECT_EQ(t.hardness(Vec3(5.0, 5.0, t.surfaceHeight(5.0, 5.0) - 1e-3)), 3.0);
  EXPECT_NEAR(t.matterVolume() - v0, -3.2, 1e-9);
  double ero = 0;
  for (float e : t.erosion().values()) ero += e;
  EXPECT_NEAR(ero * t.cellArea(), 3.2, 1e-5);
}

TEST(LayeredTerrain, DepositionAddsOneMergedSedimentLayerAndConserves) {
  LayeredTerrain t = twoLayers();
  const double v0 = t.matterVolume();
  const Vec3 c(10.2, 9.8, 6.0);
  EXPECT_NEAR(t.applyChange(c, 1.5, 0.4), 0.4, 1e-12);
  EXPECT_NEAR(t.applyChange(c, 1.5, 0.3), 0.3, 1e-12);
  EXPECT_NEAR(t.matterVolume() - v0, 0.7, 1e-9);
  EXPECT_EQ(t.topMaterial(20, 20), 2);
  const auto st = t.stack(20, 20);
  ASSERT_EQ(st.size(), 3u);  // bedrock, sand, one sediment layer (merged)
  EXPECT_EQ(st[0].material, 0);
  EXPECT_EQ(st[1].material, 1);
  EXPECT_EQ(st[2].material, 2);
  EXPECT_GT(st[2].thickness, 0.0);
  EXPECT_NEAR(t.surface()(20, 20), 6.0 + st[2].thickness, 1e-5);
  EXPECT_EQ(t.hardness(Vec3(10.0, 10.0, t.surfaceHeight(10.0, 10.0) - 1e-6)), 0.3);
  // Removal takes the fresh sediment first.
  t.applyChange(c, 1.5, -0.7);
  EXPECT_NEAR(t.matterVolume(), v0, 1e-9);
  EXPECT_EQ(t.topMaterial(20, 20), 1);
  EXPECT_NEAR(t.materialThickness(20, 20, 1), 1.0, 1e-12);
  const Grid<std::uint32_t> top = t.topMaterialGrid();
  EXPECT_EQ(top(20, 20), 1u);
  const Grid<float> sand = t.materialThicknessGrid(1);
  EXPECT_FLOAT_EQ(sand(3, 3), 1.0f);
}

TEST(LayeredTerrain, ChangeFollowsTheNormalisedHalfSphereWithinTheRadius) {
  LayeredTerrain t = twoLayers();
  const Vec3 c(9.8, 10.1, 6.0);
  const double r = 1.7, q = -0.9;
  t.applyChange(c, r, q);
  double sumW = 0;
  for (int j = 0; j < 40; ++j) {
    for (int i = 0; i < 40; ++i) {
      const double d = std::hypot(i * 0.5 - c.x, j * 0.5 - c.y);
      if (d < r) sumW += std::sqrt(r * r - d * d);
    }
  }
  for (int j = 0; j < 40; ++j) {
    for (int i = 0; i < 40; ++i) {
      const double d = std::hypot(i * 0.5 - c.x, j * 0.5 - c.y);
      const double expected = d < r ? -q / t.cellArea() * std::sqrt(r * r - d * d) / sumW : 0.0;  // eq. 5.12
      EXPECT_NEAR(1.0 - t.materialThickness(i, j, 1), expected, 1e-12) << i << "," << j;
      EXPECT_NEAR(t.erosion()(i, j), expected, 1e-6) << i << "," << j;
    }
  }
}

TEST(LayeredTerrain, RemovingMoreThanExistsStopsAtTheBase) {
  LayeredTerrain t = twoLayers(0.05, 0.05);
  const double v0 = t.matterVolume();
  const Vec3 c(10.0, 10.0, 0.1);
  const double r = 1.1;
  int inside = 0;
  for (int j = 0; j < 40; ++j) {
    for (int i = 0; i < 40; ++i) inside += std::hypot(i * 0.5 - c.x, j * 0.5 - c.y) < r;
  }
  const double removed = t.applyChange(c, r, -50.0);
  EXPECT_NEAR(removed, -2.0 * double(0.05f) * 0.25 * inside, 1e-12);  // both (float) layers of every touched cell
  EXPECT_NEAR(t.matterVolume() - v0, removed, 1e-9);
  EXPECT_EQ(t.topMaterial(20, 20), -1);
  EXPECT_EQ(t.layerCount(20, 20), 0);
  EXPECT_EQ(t.surface()(20, 20), 0.0f);
  EXPECT_EQ(t.topMaterialGrid()(20, 20), LayeredTerrain::kNoMaterial);
  EXPECT_EQ(t.hardness(Vec3(10.0, 10.0, 0.0)), 1.0);
  // Deposition on an empty stack starts a sediment layer.
  EXPECT_NEAR(t.applyChange(c, r, 0.05), 0.05, 1e-12);
  EXPECT_EQ(t.topMaterial(20, 20), 2);
}

TEST(LayeredTerrain, GeometryIsTheSurfaceOfTheStacks) {
  LayeredTerrain t = twoLayers(2.0, 0.5);
  const auto hit = t.intersect(Vec3(4.1, 7.3, 10.0), Vec3(4.6, 7.0, 0.0));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->point.z, 2.5, 1e-4);
  EXPECT_NEAR(angleDeg(hit->normal, Vec3(0, 0, 1)), 0.0, 1e-6);
  EXPECT_TRUE(t.inside(Vec3(4.0, 4.0, 2.4)));
  EXPECT_FALSE(t.inside(Vec3(4.0, 4.0, 2.6)));
  EXPECT_FALSE(t.intersect(Vec3(4.1, 7.3, 10.0), Vec3(4.6, 7.0, 2.6)));
  const Box3 b = t.bounds();
  EXPECT_EQ(b.min, Vec3(0.0, 0.0, 0.0));
  EXPECT_NEAR(b.max.z, 2.5 + std::hypot(19.5, 19.5), 1e-6);
  EXPECT_DOUBLE_EQ(t.contactVolume(0.5), Atoll::halfSphereVolume(0.5));  // a surface: ground on one side of a contact
}

TEST(LayeredTerrain, BadInputsThrowNamingTheValue) {
  const Grid<float> base = heightGrid(4, 4, 1.0, {0.0, 0.0}, [](double, double) { return 0.0; });
  Grid<float> th(base.geometry(), 1.0f);
  expectInputError([&] { LayeredTerrain t(base, {{"rock", 0.0}}, {{0, th}}, 0); }, "materials[0].hardness", "got 0");
  expectInputError([&] { LayeredTerrain t(base, {{"rock", -2.0}}, {{0, th}}, 0); }, "materials[0].hardness", "got -2");
  expectInputError([&] { LayeredTerrain t(base, {{"", 1.0}}, {{0, th}}, 0); }, "materials[0].name", "empty");
  expectInputError([&] { LayeredTerrain t(base, {{"rock", 1.0}}, {{3, th}}, 0); }, "layers[0].material", "3");
  expectInputError([&] { LayeredTerrain t(base, {{"rock", 1.0}}, {{0, th}}, 7); }, "sedimentMaterial", "7");
  Grid<float> neg = th;
  neg(1, 2) = -0.5f;
  expectInputError([&] { LayeredTerrain t(base, {{"rock", 1.0}}, {{0, neg}}, 0); }, "layers[0].thickness", "(1, 2)");
  const Grid<float> other = heightGrid(5, 4, 1.0, {0.0, 0.0}, [](double, double) { return 1.0; });
  expectInputError([&] { LayeredTerrain t(base, {{"rock", 1.0}}, {{0, other}}, 0); }, "layers[0].thickness", "5 x 4");
  expectInputError([&] { LayeredTerrain t(Grid<float>(), {{"rock", 1.0}}, {}, 0); }, "baseHeight", "0 x 0");
  LayeredTerrain t(base, {{"rock", 1.0}}, {{0, th}}, 0);
  expectInputError([&] { t.applyChange(Vec3(1, 1, 1), -1.0, 1.0); }, "radius", "got -1");
  expectInputError([&] { t.applyChange(Vec3(1, 1, kNaN), 1.0, 1.0); }, "center", "nan");
  expectInputError([&] { t.stack(4, 0); }, "cell", "(4, 0)");
  expectInputError([&] { t.materialThickness(0, 0, 1); }, "material", "1");
}

// =============================================================================================
// Density voxels

TEST(DensityVoxels, DepositThenRemoveChangesMatterByExactlyQ) {
  const Grid3Geometry g = voxelGeometry(20, 20, 20, 0.5, Vec3(-1.0, 2.0, 0.0));
  DensityVoxels t(slab(g, 4.3));
  const Vec3 c(4.1, 6.9, 4.3);
  const double v0 = t.matterVolume();
  const double added = t.applyChange(c, 1.3, 0.6);
  EXPECT_NEAR(added, 0.6, 1e-6);
  EXPECT_NEAR(t.matterVolume() - v0, added, 1e-9);
  const double removed = t.applyChange(c, 1.3, -1.1);
  EXPECT_NEAR(removed, -1.1, 1e-6);
  EXPECT_NEAR(t.matterVolume() - v0, added + removed, 1e-9);
  for (float d : t.density().values()) {
    EXPECT_GE(d, 0.0f);
    EXPECT_LE(d, 1.0f);
  }
  double ero = 0, dep = 0;
  for (float e : t.erosion().values()) ero += e;
  for (float d : t.deposition().values()) dep += d;
  EXPECT_NEAR(dep * t.voxelVolume(), 0.6, 1e-5);
  EXPECT_NEAR(ero * t.voxelVolume(), 1.1, 1e-5);
  EXPECT_DOUBLE_EQ(t.contactVolume(0.5), Atoll::sphereVolume(0.5));  // a volume: ground all around a contact
  EXPECT_EQ(t.name(), "density voxels");
}

TEST(VoxelLattice, CachedBallsEqualBallsBuiltPerCall) {
  // The first 8 radii are cached, later ones built per call: both must give the same ball.
  const Grid3Geometry g = voxelGeometry(20, 20, 20, 0.5, Vec3(-1.0, 2.0, 0.25));
  const VoxelLattice warm(g), cold(g);
  std::vector<VoxelWeight> a, b;
  for (int n = 0; n < 8; ++n) warm.ball(Vec3(4.0, 7.0, 5.0), 0.3 + 0.1 * n, a);  // fill the cache
  for (int n = 0; n < 8; ++n) cold.ball(Vec3(4.0, 7.0, 5.0), 5.0 + 0.1 * n, a);  // and this one with others
  const Vec3 centres[] = {{4.03, 7.11, 5.27}, {-0.9, 2.1, 0.3}, {8.6, 11.7, 9.9}, {3.3, 6.5, 0.4}};
  for (const Vec3& c : centres) {
    for (double r : {0.3, 0.6, 1.1}) {
      ASSERT_EQ(warm.ball(c, r, a), cold.ball(c, r, b));
      ASSERT_EQ(a.size(), b.size());
      for (std::size_t m = 0; m < a.size(); ++m) {
        EXPECT_EQ(a[m].index, b[m].index);
        EXPECT_EQ(a[m].weight, b[m].weight);  // bitwise
      }
      // The weights are eq. 5.15's about the centre snapped to a quarter voxel, in (0, 1].
      double sum = 0.0;
      for (const VoxelWeight& v : a) {
        EXPECT_GE(v.weight, 0.0);
        EXPECT_LE(v.weight, 1.0);
        sum += v.weight;
      }
      EXPECT_NEAR(warm.ballWeightSum(warm.ball(c, r)), sum, 1e-12);
    }
  }
  // A radius far larger than the grid costs the grid, not the ball: every voxel, at once.
  ASSERT_TRUE(cold.ball(Vec3(4.0, 7.0, 5.0), 1e5, a));
  EXPECT_EQ(a.size(), g.count());
  // A ball wholly outside the grid touches nothing; a tiny one the voxel holding its centre.
  EXPECT_FALSE(warm.ball(Vec3(50.0, 50.0, 50.0), 1.0, a));
  ASSERT_TRUE(warm.ball(Vec3(4.01, 7.01, 5.01), 0.01, a));
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].weight, 1.0);
}

TEST(DensityVoxels, WeightsAreLinearInDistanceAndStayInTheBall) {
  const Grid3Geometry g = voxelGeometry(16, 16, 16, 1.0);
  DensityVoxels t(Grid3<float>(g, 0.0f));
  const double r = 3.2, q = 2.0;
  t.applyChange(Vec3(7.3, 8.1, 7.6), r, q);
  // The ball is taken around the centre snapped to the nearest quarter voxel.
  const Vec3 c(7.25, 8.0, 7.5);
  double sumW = 0;
  for (int k = 0; k < 16; ++k) {
    for (int j = 0; j < 16; ++j) {
      for (int i = 0; i < 16; ++i) {
        const double d = glm::length(g.position(i, j, k) - c);
        if (d < r) sumW += 1.0 - d / r;
      }
    }
  }
  for (int k = 0; k < 16; ++k) {
    for (int j = 0; j < 16; ++j) {
      for (int i = 0; i < 16; ++i) {
        const double d = glm::length(g.position(i, j, k) - c);
        const double v = t.density()(i, j, k);
        if (d >= r) {
          EXPECT_EQ(v, 0.0) << i << "," << j << "," << k;
        } else {
          EXPECT_NEAR(v, q * (1.0 - d / r) / sumW, 1e-7);  // eq. 5.15
        }
      }
    }
  }
}

TEST(DensityVoxels, OverflowIsPushedUpwardsAndConserved) {
  const Grid3Geometry g = voxelGeometry(8, 8, 12, 1.0);
  DensityVoxels t(slab(g, 6.5));  // voxels k <= 6 full (centres 0..6, top face at 6.5)
  const double v0 = t.matterVolume();
  const double added = t.applyChange(Vec3(3.5, 3.5, 3.0), 1.5, 2.0);  // deep inside the full part
  EXPECT_NEAR(added, 2.0, 1e-6);
  EXPECT_NEAR(t.matterVolume() - v0, 2.0, 1e-9);
  double above = 0;
  for (int k = 0; k < 12; ++k) {
    for (int j = 0; j < 8; ++j) {
      for (int i = 0; i < 8; ++i) {
        const float v = t.density()(i, j, k);
        if (k > 6) above += v;
        const bool besideTheColumn = i < 2 || i > 5 || j < 2 || j > 5;
        // Full below, unchanged beside: the excess went straight up.
        EXPECT_EQ(v, k <= 6 ? 1.0f : (besideTheColumn ? 0.0f : v)) << i << "," << j << "," << k;
      }
    }
  }
  EXPECT_NEAR(above, 2.0, 1e-6);
  // A full grid has no room: the excess leaving the top is not applied.
  DensityVoxels full(Grid3<float>(voxelGeometry(4, 4, 4, 1.0), 1.0f));
  EXPECT_EQ(full.applyChange(Vec3(1.5, 1.5, 1.5), 1.0, 0.5), 0.0);
  EXPECT_EQ(full.matterVolume(), 64.0);
}

TEST(DensityVoxels, RemovalShortfallIsTakenFromTheRestOfTheBall) {
  const Grid3Geometry g = voxelGeometry(12, 12, 12, 1.0);
  DensityVoxels t(slab(g, 5.5));  // k <= 5 full, above empty
  const double v0 = t.matterVolume();
  // Centred on the surface: half the ball's weight is on empty voxels.
  const double removed = t.applyChange(Vec3(5.5, 5.5, 5.5), 2.2, -3.0);
  EXPECT_NEAR(removed, -3.0, 1e-6);
  EXPECT_NEAR(t.matterVolume() - v0, removed, 1e-9);
  for (int k = 0; k < 12; ++k) {
    for (int j = 0; j < 12; ++j) {
      for (int i = 0; i < 12; ++i) {
        if (glm::length(g.position(i, j, k) - Vec3(5.5, 5.5, 5.5)) >= 2.2) {
          EXPECT_EQ(t.density()(i, j, k), k <= 5 ? 1.0f : 0.0f);
        }
      }
    }
  }
  // Asking for more than the ball holds removes what it holds.
  Grid3<float> sparse(g, 0.0f);
  sparse(5, 5, 5) = 0.25f;
  sparse(6, 5, 5) = 0.5f;
  DensityVoxels s(sparse);
  EXPECT_NEAR(s.applyChange(Vec3(5.5, 5.0, 5.0), 3.0, -10.0), -0.75, 1e-7);
  EXPECT_EQ(s.matterVolume(), 0.0);
}

TEST(DensityVoxels, IntersectSlabAndSlope) {
  const Grid3Geometry g = voxelGeometry(16, 16, 16, 0.5, Vec3(0.0, 0.0, 0.0));
  DensityVoxels flat(slab(g, 3.25));  // the 0.5 crossing of the trilinear field: the face at 3.25
  const auto hit = flat.intersect(Vec3(2.1, 3.3, 7.0), Vec3(4.2, 2.0, -0.1));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->point.z, 3.25, 0.1 * 0.5);
  EXPECT_NEAR(angleDeg(hit->normal, Vec3(0, 0, 1)), 0.0, 1e-6);
  EXPECT_TRUE(flat.inside(Vec3(3.0, 3.0, 3.0)));
  EXPECT_FALSE(flat.inside(Vec3(3.0, 3.0, 3.5)));
  EXPECT_FALSE(flat.intersect(Vec3(1.0, 1.0, 6.0), Vec3(6.0, 5.0, 3.6)));
  // 45 degree slope: density linear in (x - z), ground where z < x.
  Grid3<float> slope(g, 0.0f);
  for (int k = 0; k < 16; ++k) {
    for (int j = 0; j < 16; ++j) {
      for (int i = 0; i < 16; ++i) {
        const Vec3 p = g.position(i, j, k);
        slope(i, j, k) = static_cast<float>(std::clamp(0.5 + (p.x - p.z) / 4.0, 0.0, 1.0));
      }
    }
  }
  DensityVoxels s(slope);
  const auto sh = s.intersect(Vec3(3.6, 3.9, 7.0), Vec3(3.6, 3.9, 0.0));
  ASSERT_TRUE(sh);
  EXPECT_NEAR(sh->point.z, 3.6, 1e-3);
  EXPECT_LT(angleDeg(sh->normal, Vec3(-1.0, 0.0, 1.0)), 2.0);
  EXPECT_EQ(s.normal(Vec3(3.0, 3.0, 30.0)), Vec3(0.0, 0.0, 1.0));  // empty all around: the +Z fallback
}

TEST(DensityVoxels, HardnessIsTheSoftestNearbyMaterialAndSteersRemoval) {
  const Grid3Geometry g = voxelGeometry(10, 10, 10, 1.0);
  Grid3<float> hard(g, 4.0f);
  for (int k = 0; k < 10; ++k) {
    for (int j = 0; j < 10; ++j) hard(5, j, k) = 0.5f;  // a soft vertical seam at i = 5
  }
  DensityVoxels t(slab(g, 6.5), hard);
  EXPECT_EQ(t.hardness(Vec3(5.4, 5.0, 5.0)), 0.5);
  EXPECT_EQ(t.hardness(Vec3(2.0, 5.0, 5.0)), 4.0);
  EXPECT_EQ(t.hardness(Vec3(2.0, 5.0, 9.0)), 4.0);  // all empty around: the voxel's own value
  const double v0 = t.matterVolume();
  const double removed = t.applyChange(Vec3(5.0, 5.0, 5.0), 1.5, -1.0);
  EXPECT_NEAR(removed, -1.0, 1e-6);
  EXPECT_NEAR(t.matterVolume() - v0, removed, 1e-12);
  EXPECT_LT(t.density()(5, 5, 5), t.density()(4, 5, 5));  // the seam goes first
  DensityVoxels plain(slab(g, 6.5));
  EXPECT_EQ(plain.hardness(Vec3(5.0, 5.0, 5.0)), 1.0);
}

TEST(DensityVoxels, BadInputsThrowNamingTheValue) {
  expectInputError([] { DensityVoxels t{Grid3<float>()}; }, "density", "0 x 0 x 0");
  Grid3Geometry g = voxelGeometry(3, 3, 3, 0.0);
  expectInputError([&] { DensityVoxels t{Grid3<float>(g)}; }, "density.geometry.voxelSize", "got 0");
  g.voxelSize = -1.0;
  expectInputError([&] { DensityVoxels t{Grid3<float>(g)}; }, "density.geometry.voxelSize", "got -1");
  g.voxelSize = 1.0;
  Grid3<float> d(g, 0.5f);
  d(1, 2, 0) = 1.5f;
  expectInputError([&] { DensityVoxels t{d}; }, "density", "(1, 2, 0)");
  d(1, 2, 0) = std::numeric_limits<float>::quiet_NaN();
  expectInputError([&] { DensityVoxels t{d}; }, "density", "nan");
  d(1, 2, 0) = 0.5f;
  Grid3<float> h(g, 1.0f);
  h(0, 0, 2) = 0.0f;
  expectInputError([&] { DensityVoxels t(d, h); }, "hardness", "(0, 0, 2)");
  expectInputError([&] { DensityVoxels t(d, Grid3<float>(voxelGeometry(2, 3, 3, 1.0), 1.0f)); }, "hardness", "geometry");
  DensityVoxels t(d);
  expectInputError([&] { t.applyChange(Vec3(1, 1, 1), 0.0, 1.0); }, "radius", "got 0");
  expectInputError([&] { t.applyChange(Vec3(kNaN, 1, 1), 1.0, 1.0); }, "center", "nan");
  expectInputError([&] { t.applyChange(Vec3(1, 1, 1), 1.0, std::numeric_limits<double>::infinity()); }, "volume", "inf");
}

// =============================================================================================
// Binary voxels

TEST(BinaryVoxels, FlipsAreWholeVoxelsWithTheRightSign) {
  const Grid3Geometry g = voxelGeometry(16, 16, 16, 0.5);
  BinaryVoxels t(occupancy(g, [](const Vec3& p) { return p.z < 4.0; }));
  const double vv = t.voxelVolume();
  const double v0 = t.matterVolume();
  EXPECT_EQ(v0, 16 * 16 * 8 * vv);
  double total = 0;
  int flippedOnce = 0;
  for (int n = 0; n < 100; ++n) {
    const double r = t.applyChange(Vec3(3.9, 4.1, 4.0), 1.0, -0.1);
    EXPECT_LE(r, 0.0);
    EXPECT_NEAR(r / vv, std::round(r / vv), 1e-9);
    flippedOnce += r < 0.0;
    total += r;
  }
  EXPECT_GT(flippedOnce, 0);
  EXPECT_EQ(t.matterVolume() - v0, total);
  EXPECT_LE(-total, 100 * 0.1 + 1e-9);  // never more than asked for: counts are floored
  for (std::size_t i = 0; i < t.hits().size(); ++i) {
    const std::int32_t h = t.hits().values()[i];
    EXPECT_TRUE(t.occupancy().values()[i] ? h >= 0 : h <= 0) << i;
  }
  // Deposition refills: positive whole voxels.
  double back = 0;
  for (int n = 0; n < 100; ++n) {
    const double r = t.applyChange(Vec3(3.9, 4.1, 4.0), 1.0, 0.1);
    EXPECT_GE(r, 0.0);
    EXPECT_NEAR(r / vv, std::round(r / vv), 1e-9);
    back += r;
  }
  EXPECT_GT(back, 0.0);
  EXPECT_EQ(t.matterVolume() - v0, total + back);
  EXPECT_DOUBLE_EQ(t.contactVolume(0.5), Atoll::sphereVolume(0.5));  // a volume: ground all around a contact
}

TEST(BinaryVoxels, CountsFollowEq516AndStayInTheBall) {
  const Grid3Geometry g = voxelGeometry(12, 12, 12, 1.0);
  BinaryVoxelParams params;
  params.hitsPerVoxel = 1000.0;
  params.criticalHits = 1000000;
  BinaryVoxels t(Grid3<std::uint8_t>(g, 1), params);
  const double r = 2.6, q = -1.5;
  EXPECT_EQ(t.applyChange(Vec3(5.2, 6.1, 5.7), r, q), 0.0);
  // The ball is taken around the centre snapped to the nearest quarter voxel.
  const Vec3 c(5.25, 6.0, 5.75);
  double sumW = 0;
  for (int k = 0; k < 12; ++k)
    for (int j = 0; j < 12; ++j)
      for (int i = 0; i < 12; ++i) {
        const double d = glm::length(g.position(i, j, k) - c);
        if (d < r) sumW += 1.0 - d / r;
      }
  for (int k = 0; k < 12; ++k)
    for (int j = 0; j < 12; ++j)
      for (int i = 0; i < 12; ++i) {
        const double d = glm::length(g.position(i, j, k) - c);
        const std::int32_t expected = d < r ? static_cast<std::int32_t>(std::floor(1000.0 * 1.5 * (1.0 - d / r) / sumW)) : 0;
        EXPECT_EQ(t.hits()(i, j, k), expected) << i << "," << j << "," << k;
      }
}

TEST(BinaryVoxels, CriticalCountAndHardnessDecideTheFlip) {
  const Grid3Geometry g = voxelGeometry(5, 5, 5, 1.0);
  BinaryVoxelParams params;
  params.hitsPerVoxel = 10.0;
  params.criticalHits = 25;
  Grid3<float> hard(g, 1.0f);
  hard(3, 2, 2) = 2.0f;
  BinaryVoxels t(Grid3<std::uint8_t>(g, 1), params, hard);
  // A radius below the voxel spacing touches the voxel containing the centre only, 10 counts per m^3.
  EXPECT_EQ(t.applyChange(Vec3(2.0, 2.0, 2.0), 0.4, -1.0), 0.0);   // 10
  EXPECT_EQ(t.applyChange(Vec3(2.0, 2.0, 2.0), 0.4, -1.0), 0.0);   // 20
  EXPECT_EQ(t.applyChange(Vec3(2.0, 2.0, 2.0), 0.4, -1.0), -1.0);  // 30 > 25: background
  EXPECT_EQ(t.occupancy()(2, 2, 2), 0);
  EXPECT_EQ(t.hits()(2, 2, 2), 0);
  for (int n = 0; n < 5; ++n) EXPECT_EQ(t.applyChange(Vec3(3.0, 2.0, 2.0), 0.4, -1.0), 0.0);  // 50, needs > 50
  EXPECT_EQ(t.applyChange(Vec3(3.0, 2.0, 2.0), 0.4, -1.0), -1.0);
  EXPECT_EQ(t.hardness(Vec3(3.0, 2.0, 2.0)), 1.0);  // the hard voxel is gone; ground neighbours are 1
  // Deposition brings a background voxel back.
  EXPECT_EQ(t.applyChange(Vec3(2.0, 2.0, 2.0), 0.4, 3.0), 1.0);
  EXPECT_EQ(t.occupancy()(2, 2, 2), 1);
  EXPECT_EQ(t.groundCount(), 124u);
}

TEST(BinaryVoxels, DdaIntersectSlabAndStaircase) {
  const Grid3Geometry g = voxelGeometry(20, 20, 20, 0.5, Vec3(0.25, 0.25, 0.25));  // faces at whole/half metres
  BinaryVoxels flat(occupancy(g, [](const Vec3& p) { return p.z < 4.0; }));
  const auto hit = flat.intersect(Vec3(2.3, 6.1, 9.0), Vec3(5.3, 3.3, 1.0));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->point.z, 4.0, 1e-5);
  EXPECT_NEAR(hit->t, 5.0 / 8.0, 1e-5);
  EXPECT_TRUE(flat.inside(hit->point));
  EXPECT_NEAR(angleDeg(hit->normal, Vec3(0, 0, 1)), 0.0, 1e-9);
  EXPECT_FALSE(flat.intersect(Vec3(1.0, 1.0, 9.0), Vec3(9.0, 8.0, 4.1)));
  EXPECT_FALSE(flat.intersect(Vec3(-3.0, 1.0, 9.0), Vec3(-3.0, 1.0, 1.0)));  // beside the grid
  EXPECT_TRUE(flat.inside(Vec3(1.0, 1.0, 3.9)));
  EXPECT_FALSE(flat.inside(Vec3(1.0, 1.0, 4.1)));
  EXPECT_FALSE(flat.inside(Vec3(-1.0, 1.0, 1.0)));
  // Staircase approximating the 45 degree plane z = x.
  BinaryVoxels stairs(occupancy(g, [](const Vec3& p) { return p.z < p.x; }));
  const auto sh = stairs.intersect(Vec3(5.1, 5.0, 9.8), Vec3(5.1, 5.0, 0.5));
  ASSERT_TRUE(sh);
  EXPECT_NEAR(sh->point.z, 5.1, 0.5);
  EXPECT_LT(angleDeg(sh->normal, Vec3(-1.0, 0.0, 1.0)), 3.0);
  EXPECT_LT(angleDeg(stairs.normal(Vec3(5.0, 5.0, 4.9)), Vec3(-1.0, 0.0, 1.0)), 3.0);
}

TEST(BinaryVoxels, BadInputsThrowNamingTheValue) {
  expectInputError([] { BinaryVoxels t{Grid3<std::uint8_t>()}; }, "occupancy", "0 x 0 x 0");
  const Grid3Geometry g = voxelGeometry(3, 3, 3, 1.0);
  BinaryVoxelParams p;
  p.criticalHits = 0;
  expectInputError([&] { BinaryVoxels t(Grid3<std::uint8_t>(g, 1), p); }, "params.criticalHits", "0");
  p.criticalHits = 10;
  p.hitsPerVoxel = -3.0;
  expectInputError([&] { BinaryVoxels t(Grid3<std::uint8_t>(g, 1), p); }, "params.hitsPerVoxel", "got -3");
  expectInputError([&] { BinaryVoxels t(Grid3<std::uint8_t>(voxelGeometry(3, 3, 3, kNaN), 1)); }, "occupancy.geometry.voxelSize",
                   "nan");
  BinaryVoxels t(Grid3<std::uint8_t>(g, 1));
  expectInputError([&] { t.applyChange(Vec3(1, 1, 1), -0.5, 1.0); }, "radius", "-0.5");
  expectInputError([&] { t.applyChange(Vec3(1, 1, 1), 1.0, kNaN); }, "volume", "nan");
}

// =============================================================================================
// Concurrency: const queries from two threads give the same answers as from one.

TEST(TerrainThreads, ConcurrentIntersectMatchesSerial) {
  HeightFieldTerrain hf(hills());
  const auto s1 = segments(hf.bounds(), 4000);
  expectSameHits(intersectAll(hf, s1, 1), intersectAll(hf, s1, 2));

  const Grid3Geometry g = voxelGeometry(24, 24, 24, 0.5);
  Grid3<float> d = slab(g, 5.0);
  for (int k = 0; k < 24; ++k)
    for (int j = 0; j < 24; ++j)
      for (int i = 0; i < 24; ++i) {
        const Vec3 p = g.position(i, j, k);
        d(i, j, k) = static_cast<float>(std::clamp(0.5 + (4.0 + std::sin(p.x) * std::cos(p.y) - p.z) / 1.0, 0.0, 1.0));
      }
  DensityVoxels dv(d);
  const auto s2 = segments(dv.bounds(), 4000);
  expectSameHits(intersectAll(dv, s2, 1), intersectAll(dv, s2, 2));

  BinaryVoxels bv(occupancy(g, [](const Vec3& p) { return p.z < 4.0 + std::sin(p.x) * std::cos(p.y); }));
  expectSameHits(intersectAll(bv, s2, 1), intersectAll(bv, s2, 2));
}

// =============================================================================================
// Files

TEST(VoxelVdb, DensityRoundTripKeepsValuesAndPlacement) {
  TempDir dir;
  const Grid3Geometry g = voxelGeometry(18, 14, 12, 0.5, Vec3(1.5, -2.0, 0.25));
  DensityVoxels t(slab(g, 3.1));
  t.applyChange(Vec3(5.0, 1.0, 3.1), 1.2, -0.4);
  t.applyChange(Vec3(7.0, 2.0, 3.1), 1.2, 0.3);
  const std::string path = dir.file("density.vdb");
  Atoll::io::writeDensityVoxels(path, t);
  const auto summary = Atoll::io::readVdbSummary(path);
  ASSERT_EQ(summary.grids.size(), 3u);  // (OpenVDB lists them by name)
  std::set<std::string> names;
  for (const auto& grid : summary.grids) {
    names.insert(grid.name);
    EXPECT_EQ(grid.type, "float");
    EXPECT_EQ(grid.voxelSize, 0.5);
    EXPECT_NE(grid.compression.find("zip"), std::string::npos) << grid.compression;
    EXPECT_GT(grid.activeVoxelCount, 0u) << grid.name;
  }
  EXPECT_EQ(names, (std::set<std::string>{"density", "erosion", "deposition"}));
  for (const char* name : {"density", "erosion", "deposition"}) {
    const Grid3<float>* src = std::string(name) == "density"   ? &t.density()
                              : std::string(name) == "erosion" ? &t.erosion()
                                                               : &t.deposition();
    const Grid3<float> back = Atoll::io::readVdbFloatGrid(path, name);
    EXPECT_EQ(back.geometry().voxelSize, 0.5);
    // Every voxel read back sits where it was and holds its value; every other is ~0.
    const Vec3 off = (back.geometry().origin - g.origin) / g.voxelSize;
    const int oi = int(std::lround(off.x)), oj = int(std::lround(off.y)), ok = int(std::lround(off.z));
    EXPECT_NEAR(glm::length(off - Vec3(oi, oj, ok)), 0.0, 1e-9) << name;
    double sumSrc = 0, sumBack = 0;
    for (int k = 0; k < g.nz; ++k)
      for (int j = 0; j < g.ny; ++j)
        for (int i = 0; i < g.nx; ++i) {
          const float v = (*src)(i, j, k);
          sumSrc += v;
          const int bi = i - oi, bj = j - oj, bk = k - ok;
          const bool in = back.geometry().contains(bi, bj, bk);
          const float w = in ? back(bi, bj, bk) : 0.0f;
          if (v > 1e-6f) {
            EXPECT_TRUE(in) << name << " " << i << "," << j << "," << k;
            EXPECT_EQ(w, v) << name << " " << i << "," << j << "," << k;
          } else {
            EXPECT_EQ(w, 0.0f);
          }
          if (in) {
            EXPECT_LT(glm::length(back.geometry().position(bi, bj, bk) - g.position(i, j, k)), 1e-9);
          }
        }
    for (float v : back.values()) sumBack += v;
    EXPECT_NEAR(sumBack, sumSrc, 1e-3) << name;
  }
  // A binary terrain writes its occupancy as 0 / 1 density.
  BinaryVoxels b(occupancy(g, [](const Vec3& p) { return p.z < 2.0; }));
  Atoll::io::writeBinaryVoxels(dir.file("binary.vdb"), b);
  const Grid3<float> occ = Atoll::io::readVdbFloatGrid(dir.file("binary.vdb"), "density");
  double ones = 0;
  for (float v : occ.values()) ones += v;
  EXPECT_EQ(ones, double(b.groundCount()));
}

TEST(VoxelVdb, VectorGridRoundTripKeepsValuesAndPlacement) {
  TempDir dir;
  const Grid3Geometry g = voxelGeometry(9, 7, 5, 2.0, Vec3(-10.0, 4.0, -3.0));
  Grid3<Vec3> v(g);
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) v(i, j, k) = Vec3(i * 0.5, -j * 0.25, (i + j + k) % 3 == 0 ? 0.0 : k + 0.125);
  v(0, 0, 0) = Vec3(0.0);  // a zero corner: still part of the box
  const std::string path = dir.file("flow.vdb");
  Atoll::io::writeVectorVdb(path, "velocity", v);
  const Grid3<Vec3> back = Atoll::io::readVdbVectorGrid(path, "velocity");
  ASSERT_EQ(back.geometry().nx, g.nx);
  ASSERT_EQ(back.geometry().ny, g.ny);
  ASSERT_EQ(back.geometry().nz, g.nz);
  EXPECT_EQ(back.geometry().voxelSize, 2.0);
  EXPECT_NEAR(glm::length(back.geometry().origin - g.origin), 0.0, 1e-12);
  for (std::size_t i = 0; i < v.size(); ++i) EXPECT_NEAR(glm::length(back.values()[i] - v.values()[i]), 0.0, 1e-6);
  const auto summary = Atoll::io::readVdbSummary(path);
  ASSERT_EQ(summary.grids.size(), 1u);
  EXPECT_EQ(summary.grids[0].type, "vec3s");
  EXPECT_EQ(summary.grids[0].activeVoxelCount, g.count());
}

TEST(VoxelVdb, ReadErrorsNameThePathAndGrid) {
  TempDir dir;
  const std::string path = dir.file("d.vdb");
  Grid3<float> d(voxelGeometry(4, 4, 4, 1.0), 0.5f);
  Grid3<float> zero(voxelGeometry(4, 4, 4, 1.0), 0.0f);
  Atoll::io::writeDensityVdb(path, {{"density", &d}, {"empty", &zero}});
  auto expectIo = [](const std::function<void()>& f, const std::string& a, const std::string& b) {
    try {
      f();
      ADD_FAILURE() << "no IoError";
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find(a), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(b), std::string::npos) << e.what();
    }
  };
  expectIo([&] { Atoll::io::readVdbVectorGrid(path, "velocity"); }, path, "velocity");
  expectIo([&] { Atoll::io::readVdbVectorGrid(path, "density"); }, path, "not a vector grid");
  expectIo([&] { Atoll::io::readVdbFloatGrid(path, "empty"); }, "empty", "no active voxel");
  expectIo([&] { Atoll::io::readVdbVectorGrid(dir.file("missing.vdb"), "velocity"); }, "missing.vdb", "velocity");
  // A tall tiled volume whose dense box exceeds 2^25 voxels.
  const Grid<float> tall = heightGrid(128, 128, 1.0, {0.0, 0.0}, [](double, double) { return 9000.0; });
  const std::string big = dir.file("tall.vdb");
  Atoll::io::writeHeightFieldVdb(big, tall, 1.0, 0.0);
  expectInputError([&] { Atoll::io::readVdbFloatGrid(big, "density"); }, "gridName", "at most 33554432");
}

TEST(VoxelVdb, WriteBadInputsThrow) {
  TempDir dir;
  const std::string path = dir.file("x.vdb");
  Grid3<float> d(voxelGeometry(2, 2, 2, 1.0), 0.5f);
  expectInputError([&] { Atoll::io::writeDensityVdb(path, {}); }, "grids", "no grid");
  expectInputError([&] { Atoll::io::writeDensityVdb(path, {{"density", nullptr}}); }, "grids[0]", "null");
  expectInputError([&] { Atoll::io::writeDensityVdb(path, {{"", &d}}); }, "grids[0].name", "empty");
  expectInputError([&] { Atoll::io::writeDensityVdb(path, {{"a", &d}, {"a", &d}}); }, "grids[1].name", "repeated");
  Grid3<float> bad = d;
  bad(1, 0, 1) = std::numeric_limits<float>::infinity();
  expectInputError([&] { Atoll::io::writeDensityVdb(path, {{"density", &bad}}); }, "grids[0]", "(1, 0, 1)");
  Grid3<float> flat(voxelGeometry(2, 2, 2, 0.0), 0.5f);
  expectInputError([&] { Atoll::io::writeDensityVdb(path, {{"density", &flat}}); }, "voxelSize", "got 0");
  Grid3<float> empty;
  expectInputError([&] { Atoll::io::writeDensityVdb(path, {{"density", &empty}}); }, "grids[0]", "0 x 0 x 0");
  Grid3<Vec3> v(voxelGeometry(2, 2, 2, 1.0));
  expectInputError([&] { Atoll::io::writeVectorVdb(path, "", v); }, "gridName", "empty");
  v(1, 1, 1) = Vec3(kNaN, 0, 0);
  expectInputError([&] { Atoll::io::writeVectorVdb(path, "velocity", v); }, "velocity", "nan");
  try {
    Atoll::io::writeDensityVdb("/nonexistent_atoll_dir/sub/out.vdb", {{"density", &d}});
    ADD_FAILURE() << "no IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_atoll_dir/sub/out.vdb"), std::string::npos);
  }
}

TEST(TerrainFiles, HeightFieldAndLayeredExrChannels) {
  TempDir dir;
  HeightFieldTerrain hf(hills());
  hf.applyChange(Vec3(5.0, 10.0, 10.0), 2.0, -0.5);
  hf.applyChange(Vec3(9.0, 12.0, 10.0), 2.0, 0.5);
  const std::string path = dir.file("hf.exr");
  Atoll::io::writeHeightFieldErosionExr(path, hf);
  const Atoll::io::ExrImage img = Atoll::io::readExr(path);
  ASSERT_EQ(img.floats.count("height"), 1u);
  ASSERT_EQ(img.floats.count("erosion"), 1u);
  ASSERT_EQ(img.floats.count("deposition"), 1u);
  EXPECT_EQ(img.floats.at("height").values(), hf.heights().values());
  EXPECT_EQ(img.floats.at("erosion").values(), hf.erosion().values());
  EXPECT_EQ(img.floats.at("deposition").values(), hf.deposition().values());

  LayeredTerrain lt = twoLayers();
  lt.applyChange(Vec3(10.0, 10.0, 6.0), 1.5, 0.4);
  Atoll::io::writeLayeredTerrainExr(dir.file("layers.exr"), lt);
  const Atoll::io::ExrImage li = Atoll::io::readExr(dir.file("layers.exr"));
  EXPECT_EQ(li.uints.at("topMaterial").values(), lt.topMaterialGrid().values());
  EXPECT_EQ(li.floats.at("thickness.sediment").values(), lt.materialThicknessGrid(2).values());
  EXPECT_EQ(li.floats.at("height").values(), lt.surface().values());
  EXPECT_EQ(li.floats.count("thickness.bedrock"), 1u);
}
