/// @file test_exposure.cpp
/// @brief Sky exposure against closed forms and brute-force view factors.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>

#include "atoll/core/Error.h"
#include "atoll/terrain/SkyExposure.h"

using Atoll::Grid;
using Atoll::GridGeometry;
using Atoll::InputError;
using Atoll::terrain::skyExposure;

namespace {

GridGeometry geom(int nx, int ny, Atoll::Vec2 origin, double cell) {
  GridGeometry g;
  g.nx = nx;
  g.ny = ny;
  g.origin = origin;
  g.cellSize = {cell, cell};
  return g;
}

/// Cosine-weighted fraction of the hemisphere seen from the origin through the rectangle
/// [-a, a] x [-a, a] at height d (view factor to a parallel square), by midpoint integration of
/// cos^2(theta) / (pi r^2) = d^2 / (pi r^4) over the square.
double squareViewFactor(double a, double d) {
  const int n = 800;
  const double step = 2 * a / n;
  double sum = 0;
  for (int p = 0; p < n; ++p) {
    const double x = -a + (p + 0.5) * step;
    for (int q = 0; q < n; ++q) {
      const double y = -a + (q + 0.5) * step;
      const double r2 = x * x + y * y + d * d;
      sum += d * d / (M_PI * r2 * r2);
    }
  }
  return sum * step * step;
}

Grid<float> bumpyTerrain() {
  Grid<float> h(geom(48, 40, {500.0, -300.0}, 0.5));
  for (int j = 0; j < h.ny(); ++j)
    for (int i = 0; i < h.nx(); ++i)
      h(i, j) = float(3.0 * std::sin(i * 0.37) * std::cos(j * 0.29) + 2.0 * std::sin((i + 2 * j) * 0.11) + 0.05 * i);
  return h;
}

}  // namespace

TEST(SkyExposure, FlatPlaneSeesTheWholeSky) {
  Grid<float> h(geom(24, 20, {12345.0, -6789.0}, 0.75), 57.3f);
  const Grid<float> e = skyExposure(h, 256, 1);
  ASSERT_EQ(e.nx(), 24);
  ASSERT_EQ(e.ny(), 20);
  EXPECT_EQ(e.geometry().origin, h.geometry().origin);
  for (float v : e.values()) EXPECT_NEAR(v, 1.0f, 1e-6f);
}

TEST(SkyExposure, BottomOfVValleyMatchesClosedForm) {
  // Walls at angle alpha from the horizontal along Y. Projected onto the base disk (Nusselt),
  // the visible directions dz > tan(alpha)|dx| form the ellipse u^2/cos^2(alpha) + v^2 < 1,
  // so the cosine-weighted visible fraction is cos(alpha).
  for (double alphaDeg : {30.0, 60.0}) {
    const double alpha = alphaDeg * M_PI / 180.0;
    // Blocked rays hit a wall right beside the apex, so a short, narrow grid suffices.
    const int nx = 41, ny = 11, ic = 20, jc = 5;
    const double cell = 0.5;
    Grid<float> h(geom(nx, ny, {-10.0, 0.0}, cell));
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) h(i, j) = float(std::tan(alpha) * std::abs(i - ic) * cell);
    const Grid<float> e = skyExposure(h, 4096, 42);
    EXPECT_NEAR(e(ic, jc), std::cos(alpha), 0.01) << "alpha " << alphaDeg;
  }
}

TEST(SkyExposure, FloorOfSquarePitMatchesBruteForceViewFactor) {
  // Floor |x|, |y| <= w at z = 0, rim beyond at z = depth; the walls slope across one cell, so
  // a ray from the centre escapes exactly when it crosses z = depth within |x|, |y| < w + cell.
  const double cell = 0.5, w = 4.0, depth = 9.0;
  const int n = 61, c = 30;
  Grid<float> h(geom(n, n, {-15.0, -15.0}, cell));
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) h(i, j) = (std::abs(i - c) * cell <= w && std::abs(j - c) * cell <= w) ? 0.0f : float(depth);
  const double truth = squareViewFactor(w + cell, depth);
  ASSERT_GT(truth, 0.2);
  ASSERT_LT(truth, 0.3);
  const Grid<float> e = skyExposure(h, 4096, 3);
  EXPECT_NEAR(e(c, c), truth, 0.03 * truth) << "truth " << truth;
  // The rim is flat and open to the sky.
  EXPECT_NEAR(e(0, 0), 1.0f, 1e-6f);
}

TEST(SkyExposure, SameSeedIsBitIdenticalAcrossThreadCounts) {
  const Grid<float> h = bumpyTerrain();
  Grid<float> one, two, again;
  {
    tbb::global_control ctl(tbb::global_control::max_allowed_parallelism, 1);
    one = skyExposure(h, 64, 7);
  }
  {
    tbb::global_control ctl(tbb::global_control::max_allowed_parallelism, 2);
    two = skyExposure(h, 64, 7);
  }
  again = skyExposure(h, 64, 7);
  ASSERT_EQ(one.size(), two.size());
  EXPECT_EQ(std::memcmp(one.data(), two.data(), one.size() * sizeof(float)), 0);
  EXPECT_EQ(std::memcmp(one.data(), again.data(), one.size() * sizeof(float)), 0);
  const Grid<float> other = skyExposure(h, 64, 8);
  EXPECT_NE(std::memcmp(one.data(), other.data(), one.size() * sizeof(float)), 0);
  float lo = 1, hi = 0;
  for (float v : one.values()) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_GE(lo, 0.0f);
  EXPECT_LE(hi, 1.0f);
  EXPECT_LT(lo, 0.95f);  // the bumps do hide some sky
}

TEST(SkyExposure, BadInputsThrowTypedErrors) {
  Grid<float> h(geom(8, 8, {0, 0}, 1.0), 0.0f);
  auto expectField = [](auto&& f, const std::string& field, const std::string& fragment) {
    try {
      f();
      ADD_FAILURE() << "no InputError for " << field;
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), field);
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expectField([&] { skyExposure(h, 0, 1); }, "rays", "got 0");
  expectField([&] { skyExposure(h, 4097, 1); }, "rays", "4097");
  expectField([&] { skyExposure(Grid<float>(), 16, 1); }, "height", "empty");
  Grid<float> nan = h;
  nan(5, 6) = std::numeric_limits<float>::quiet_NaN();
  expectField([&] { skyExposure(nan, 16, 1); }, "height", "(5, 6)");
  Grid<float> badCell(geom(8, 8, {0, 0}, -1.0), 0.0f);
  expectField([&] { skyExposure(badCell, 16, 1); }, "cell_size", "positive");
}

TEST(SkyExposure, SingleRowHasNoSurfaceAndSeesEverything) {
  Grid<float> h(geom(10, 1, {0, 0}, 1.0), 3.0f);
  const Grid<float> e = skyExposure(h, 16, 1);
  for (float v : e.values()) EXPECT_EQ(v, 1.0f);
}

// The Embree library is loaded once per process, so these run in a fresh child process each
// (threadsafe death tests re-execute the test binary).
TEST(SkyExposureLoader, EnvironmentPathIsTriedFirstAndMissingSymbolsAreReported) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        // A real library without rtc* symbols: it loads, so the symbol lookup must fail.
        ::setenv("ATOLL_EMBREE_LIBRARY", "libz.so.1", 1);
        Grid<float> h(geom(4, 4, {0, 0}, 1.0), 0.0f);
        try {
          skyExposure(h, 4, 1);
        } catch (const Atoll::IoError& e) {
          const std::string what = e.what();
          std::exit(what.find("libz.so.1") != std::string::npos && what.find("rtcNewDevice") != std::string::npos ? 0 : 2);
        }
        std::exit(1);
      },
      ::testing::ExitedWithCode(0), "");
}

TEST(SkyExposureLoader, FallsBackToTheSystemLibraryWhenTheEnvironmentPathIsMissing) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        ::setenv("ATOLL_EMBREE_LIBRARY", "/nonexistent/libembree3.so.3", 1);
        Grid<float> h(geom(4, 4, {0, 0}, 1.0), 0.0f);
        const Grid<float> e = skyExposure(h, 4, 1);
        std::exit(e(1, 1) == 1.0f ? 0 : 3);
      },
      ::testing::ExitedWithCode(0), "");
}
