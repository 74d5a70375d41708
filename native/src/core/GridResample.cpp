#include "atoll/core/GridResample.h"

#include <algorithm>
#include <cmath>

#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"

namespace Atoll {

Grid<float> resampleGrid(const Grid<float>& grid, double cell, const std::string& field) {
  if (!(std::isfinite(cell) && cell > 0.0)) throw InputError(field, "must be a positive length, got " + valueText(cell) + " m");
  const GridGeometry& g = grid.geometry();
  const double width = (g.nx - 1) * g.cellSize.x, depth = (g.ny - 1) * g.cellSize.y;
  const double mx = std::max(2.0, std::floor(width / cell + 1e-9) + 1.0),
               my = std::max(2.0, std::floor(depth / cell + 1e-9) + 1.0);
  if (std::max(mx, my) > limits::kMaxGridSide || mx * my > limits::kMaxGridSamples) {
    throw InputError(field, valueText(cell) + " m cells make a grid of " + valueText(mx) + " x " + valueText(my) +
                                " samples over the " + valueText(width) + " x " + valueText(depth) + " m terrain, at most " +
                                std::to_string(limits::kMaxGridSide) + " along a side and " + valueText(limits::kMaxGridSamples) +
                                " in all");
  }
  GridGeometry out{static_cast<int>(mx), static_cast<int>(my), g.origin, {cell, cell}};
  Grid<float> r(out);
  for (int j = 0; j < out.ny; ++j) {
    const double fy = std::clamp(j * cell / g.cellSize.y, 0.0, double(g.ny - 1));
    const int iy = std::min(static_cast<int>(fy), g.ny - 2);
    const double ty = fy - iy;
    for (int i = 0; i < out.nx; ++i) {
      const double fx = std::clamp(i * cell / g.cellSize.x, 0.0, double(g.nx - 1));
      const int ix = std::min(static_cast<int>(fx), g.nx - 2);
      const double tx = fx - ix;
      const double low = grid(ix, iy) * (1.0 - tx) + grid(ix + 1, iy) * tx;
      const double high = grid(ix, iy + 1) * (1.0 - tx) + grid(ix + 1, iy + 1) * tx;
      r(i, j) = static_cast<float>(low * (1.0 - ty) + high * ty);
    }
  }
  return r;
}

double cellForSamples(int nx, int ny, Vec2 extent, const std::string& field) {
  if (nx < 2 || ny < 2) {
    throw InputError(field, "[" + std::to_string(nx) + ", " + std::to_string(ny) + "]: at least 2 samples along each side");
  }
  return std::max(extent.x / (nx - 1), extent.y / (ny - 1));
}

}  // namespace Atoll
