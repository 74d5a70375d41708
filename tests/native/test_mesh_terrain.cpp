/// @file test_mesh_terrain.cpp
/// @brief Triangle meshes as erodible terrains: geometry queries against closed forms, exact
/// volume bookkeeping of vertex moves, validation, and a whole erosion run.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <string>

#include "atoll/core/Error.h"
#include "atoll/core/Grid.h"
#include "atoll/mesh/HeightFieldMesh.h"
#include "atoll/pipeline/SceneRun.h"
#include "atoll/terrain/MeshTerrain.h"

using namespace Atoll;
using terrain::MeshTerrain;

namespace {

Grid<float> grid(int n, double cell, const std::function<double(double, double)>& h) {
  GridGeometry g;
  g.nx = g.ny = n;
  g.origin = {0.0, 0.0};
  g.cellSize = {cell, cell};
  Grid<float> out(g);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) out(i, j) = static_cast<float>(h(i * cell, j * cell));
  return out;
}

// A 10 m x 10 m slab, 5 m thick (top at z = 5, bottom at 0), 41 x 41 samples.
mesh::TriangleMesh slab() {
  return mesh::heightFieldSolid(grid(41, 0.25, [](double, double) { return 5.0; }), 0.0);
}

std::string inputError(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(MeshTerrain, ClosedSlabHasItsVolumeInsideAndSurface) {
  const MeshTerrain t(slab());
  EXPECT_TRUE(t.closed());
  EXPECT_NEAR(t.matterVolume(), 10.0 * 10.0 * 5.0, 1e-9);
  EXPECT_TRUE(t.inside(Vec3(5.0, 5.0, 2.5)));
  EXPECT_TRUE(t.inside(Vec3(0.1, 9.9, 4.9)));
  EXPECT_FALSE(t.inside(Vec3(5.0, 5.0, 5.2)));   // above
  EXPECT_FALSE(t.inside(Vec3(5.0, 5.0, -0.2)));  // below the floor
  EXPECT_FALSE(t.inside(Vec3(10.3, 5.0, 2.5)));  // beside it
  const auto top = t.intersect(Vec3(3.3, 4.4, 9.0), Vec3(3.3, 4.4, 1.0));
  ASSERT_TRUE(top);
  EXPECT_NEAR(top->point.z, 5.0 - 1.5e-5, 1e-5);  // nudged 1e-6 of the diagonal inside
  EXPECT_NEAR(top->t, 0.5, 1e-5);
  EXPECT_NEAR(top->normal.z, 1.0, 1e-12);
  const auto side = t.intersect(Vec3(12.0, 5.1, 2.0), Vec3(8.0, 5.1, 2.0));  // the +X wall, from outside
  ASSERT_TRUE(side);
  EXPECT_NEAR(side->point.x, 10.0 - 1.5e-5, 1e-5);
  EXPECT_NEAR(side->normal.x, 1.0, 1e-12);
  EXPECT_FALSE(t.intersect(Vec3(3.0, 3.0, 9.0), Vec3(3.0, 3.0, 6.0)));
  EXPECT_NEAR(t.normal(Vec3(2.0, 2.0, 7.0)).z, 1.0, 1e-12);
  const Box3 b = t.bounds();
  EXPECT_LE(b.min.x, 0.0);
  EXPECT_GE(b.max.z, 5.0 + 2.5);  // room above for emitters
}

TEST(MeshTerrain, ChangesMoveVerticesAndReportTheExactVolume) {
  MeshTerrain t(slab());
  const double v0 = t.matterVolume();
  // A small removal in the middle of the top: the vertices within R go down, nothing else moves.
  const double got = t.applyChange(Vec3(5.0, 5.0, 5.0), 1.0, -0.05);
  EXPECT_NEAR(t.matterVolume() - v0, got, 1e-9);  // exact bookkeeping
  EXPECT_NEAR(got, -0.05, 0.05 * 0.05);           // first order: within 5 % of the request
  const mesh::TriangleMesh m = t.mesh();
  double lowest = 5.0;
  for (std::size_t v = 0; v < m.positions.size() / 3; ++v) {
    const double x = m.positions[3 * v], y = m.positions[3 * v + 1], z = m.positions[3 * v + 2];
    if (std::hypot(x - 5.0, y - 5.0) >= 1.0 || z < 2.5) {
      EXPECT_NEAR(z, z < 2.5 ? 0.0 : 5.0, 1e-6) << v;  // untouched
    } else {
      lowest = std::min(lowest, z);
      EXPECT_LE(z, 5.0);
    }
  }
  EXPECT_LT(lowest, 5.0 - 1e-3);
  float eroded = 0.0f;
  for (float e : t.vertexErosion()) eroded = std::max(eroded, e);
  EXPECT_NEAR(eroded, 5.0 - lowest, 1e-5);
  // The BVH follows once the batch is done: the surface is lower there.
  t.changesApplied();
  const auto hit = t.intersect(Vec3(5.0, 5.0, 9.0), Vec3(5.0, 5.0, 1.0));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->point.z, lowest, 1e-4);
  // Deposition puts it back up; a huge request is capped (no folds) and the rest not applied.
  const double back = t.applyChange(Vec3(5.0, 5.0, 5.0), 1.0, 0.05);
  EXPECT_GT(back, 0.0);
  const double huge = t.applyChange(Vec3(5.0, 5.0, 5.0), 1.0, -1000.0);
  EXPECT_GT(huge, -1000.0 * 0.01);
  EXPECT_LT(huge, 0.0);
  // No vertex within the radius: nothing.
  EXPECT_EQ(t.applyChange(Vec3(5.0, 5.0, 50.0), 1.0, -1.0), 0.0);
}

TEST(MeshTerrain, OpenSheetCountsTheMatterAboveItsLowestPoint) {
  // A plane rising along X: z = 1 + 0.1 x over 10 m x 10 m.
  const MeshTerrain t(mesh::heightFieldMesh(grid(21, 0.5, [](double x, double) { return 1.0 + 0.1 * x; })));
  EXPECT_FALSE(t.closed());
  EXPECT_NEAR(t.matterVolume(), 10.0 * 10.0 * 0.5, 1e-6);  // the wedge above z = 1
  EXPECT_TRUE(t.inside(Vec3(5.0, 5.0, 1.2)));              // under the sheet
  EXPECT_FALSE(t.inside(Vec3(5.0, 5.0, 1.7)));
}

TEST(MeshTerrain, BadMeshesAreRejectedWithTheReason) {
  mesh::TriangleMesh flipped = slab();
  for (std::size_t k = 0; k < flipped.triangles.size(); k += 3) std::swap(flipped.triangles[k + 1], flipped.triangles[k + 2]);
  EXPECT_NE(inputError([&] { MeshTerrain t(flipped); }).find("inside out"), std::string::npos);
  mesh::TriangleMesh down = mesh::heightFieldMesh(grid(5, 1.0, [](double, double) { return 0.0; }));
  for (std::size_t k = 0; k < down.triangles.size(); k += 3) std::swap(down.triangles[k + 1], down.triangles[k + 2]);
  EXPECT_NE(inputError([&] { MeshTerrain t(down); }).find("faces down"), std::string::npos);
  mesh::TriangleMesh twice = slab();
  twice.triangles.insert(twice.triangles.end(), twice.triangles.begin(), twice.triangles.begin() + 3);
  EXPECT_NE(inputError([&] { MeshTerrain t(twice); }).find("more than two triangles"), std::string::npos);
  mesh::TriangleMesh nan = slab();
  nan.positions[7] = std::nanf("");
  EXPECT_NE(inputError([&] { MeshTerrain t(nan); }).find("vertex 2 is not finite"), std::string::npos);
  mesh::TriangleMesh outOfRange = slab();
  outOfRange.triangles[4] = 999999;
  EXPECT_NE(inputError([&] { MeshTerrain t(outOfRange); }).find("uses vertex 999999"), std::string::npos);
  EXPECT_NE(inputError([] { MeshTerrain t(mesh::TriangleMesh{}); }).find("mesh.positions"), std::string::npos);
  MeshTerrain ok(slab());
  EXPECT_NE(inputError([&] { ok.applyChange(Vec3(1, 1, 1), -1.0, 1.0); }).find("radius"), std::string::npos);
}

TEST(MeshTerrain, RainErodesAMeshAndTheBooksBalanceOnAnyThreadCount) {
  const std::string scene = R"({"erosion": {"preset": "rain", "particles": 60, "iterations": 3,
                                "terrain": {"representation": "mesh", "cells": [48, 48]}}})";
  const erosion::ErosionOutcome a = pipeline::runErosionScene(scene);
  EXPECT_EQ(a.representation, "mesh");
  const erosion::ErosionReport& r = a.report;
  EXPECT_GT(r.contacts, 0u);
  EXPECT_GT(r.detached, 0.0);
  const double scale = std::max(r.detached, r.deposited);
  EXPECT_NEAR(r.particleBalance(), 0.0, 1e-9 * scale);
  EXPECT_NEAR(r.terrainBalance(), 0.0, 1e-6 * scale);
  ASSERT_EQ(a.vertexErosion.size(), a.mesh.positions.size() / 3);
  double moved = 0.0;
  for (float e : a.vertexErosion) moved += e;
  EXPECT_GT(moved, 0.0);
  // Same mesh, bit for bit, from a run limited to one thread.
  erosion::ErosionOutcome b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = pipeline::runErosionScene(scene);
  }
  EXPECT_EQ(a.mesh.positions, b.mesh.positions);
  EXPECT_EQ(a.report.detached, b.report.detached);
}

TEST(HeightFieldSolid, IsClosedAndEnclosesTheColumnVolume) {
  // A tilted top over a floor at -2: volume = sum of the columns.
  const Grid<float> h = grid(9, 1.0, [](double x, double y) { return 0.5 * x + 0.25 * y; });
  const MeshTerrain t(mesh::heightFieldSolid(h, -2.0));
  EXPECT_TRUE(t.closed());
  EXPECT_NEAR(t.matterVolume(), 8.0 * 8.0 * (2.0 + 0.5 * 4.0 + 0.25 * 4.0), 1e-6);
  EXPECT_NE(inputError([&] { mesh::heightFieldSolid(h, 1.0); }).find("bottom"), std::string::npos);
}
