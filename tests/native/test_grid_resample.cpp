// Heights resampled on another spacing: exact on planes (bilinear reproduces them), the old
// samples kept where the new grid meets them, sizes and limits named.
#include <gtest/gtest.h>

#include "atoll/core/Error.h"
#include "atoll/core/GridResample.h"

namespace {

using Atoll::cellForSamples;
using Atoll::Grid;
using Atoll::GridGeometry;
using Atoll::resampleGrid;

Grid<float> plane(int nx, int ny, double cell, double a, double b, double c) {
  Grid<float> g(GridGeometry{nx, ny, {100.0, -50.0}, {cell, cell}});
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) g(i, j) = static_cast<float>(a * i * cell + b * j * cell + c);
  }
  return g;
}

TEST(GridResample, APlaneStaysThePlaneOnAnySpacing) {
  const Grid<float> g = plane(40, 30, 5.0, 0.3, -0.2, 12.0);
  for (double cell : {2.5, 3.0, 7.0, 13.0}) {
    const Grid<float> r = resampleGrid(g, cell, "cell_size");
    EXPECT_EQ(r.geometry().origin, g.geometry().origin);
    EXPECT_EQ(r.geometry().cellSize.x, cell);
    EXPECT_EQ(r.nx(), static_cast<int>(39 * 5.0 / cell + 1e-9) + 1);
    EXPECT_EQ(r.ny(), static_cast<int>(29 * 5.0 / cell + 1e-9) + 1);
    for (int j = 0; j < r.ny(); ++j) {
      for (int i = 0; i < r.nx(); ++i) EXPECT_NEAR(r(i, j), 0.3 * i * cell - 0.2 * j * cell + 12.0, 1e-4);
    }
  }
}

TEST(GridResample, HalvingTheCellKeepsEveryOldSample) {
  Grid<float> g(GridGeometry{5, 4, {0, 0}, {2.0, 2.0}});
  for (std::size_t k = 0; k < g.size(); ++k) g.values()[k] = static_cast<float>((k * 7919) % 13);
  const Grid<float> r = resampleGrid(g, 1.0, "cell_size");
  ASSERT_EQ(r.nx(), 9);
  ASSERT_EQ(r.ny(), 7);
  for (int j = 0; j < 4; ++j) {
    for (int i = 0; i < 5; ++i) EXPECT_EQ(r(2 * i, 2 * j), g(i, j));
  }
  EXPECT_FLOAT_EQ(r(1, 0), 0.5f * (g(0, 0) + g(1, 0)));
}

TEST(GridResample, BadCellsAndHugeGridsAreNamed) {
  const Grid<float> g = plane(10, 10, 1.0, 0, 0, 0);
  for (double bad : {0.0, -1.0, std::nan("")}) {
    try {
      resampleGrid(g, bad, "erosion.terrain.cell_size");
      FAIL() << bad;
    } catch (const Atoll::InputError& e) {
      EXPECT_EQ(e.field(), "erosion.terrain.cell_size");
    }
  }
  EXPECT_THROW(resampleGrid(plane(1000, 1000, 100.0, 0, 0, 0), 0.001, "c"), Atoll::InputError);
  EXPECT_EQ(resampleGrid(g, 100.0, "c").nx(), 2);  // at least 2 x 2
}

TEST(GridResample, CellForSamplesTakesTheLargerSpacing) {
  EXPECT_DOUBLE_EQ(cellForSamples(11, 21, {100.0, 100.0}, "cells"), 10.0);
  EXPECT_THROW(cellForSamples(1, 5, {1.0, 1.0}, "cells"), Atoll::InputError);
}

}  // namespace
