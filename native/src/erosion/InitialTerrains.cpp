#include "atoll/erosion/InitialTerrains.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"
#include "atoll/core/Noise.h"

namespace Atoll::erosion {
namespace {

// Height [m] of the named field at (x, y), for a square domain of side `extent` [m].
double heightAt(const std::string& kind, double x, double y, double extent, std::uint64_t seed) {
  const double u = x / extent, v = y / extent;
  if (kind == "mountains") {
    const double dome = std::exp(-((u - 0.5) * (u - 0.5) + (v - 0.5) * (v - 0.5)) * 6.0);
    const double ridges = 1.0 - std::abs(fractalNoise(u * 3.0, v * 3.0, seed, 5));
    return std::max(-30.0, 650.0 * dome * ridges * ridges - 40.0 + 30.0 * fractalNoise(u * 8, v * 8, seed + 7, 3));
  }
  if (kind == "slope") return 0.35 * (extent - x) + 3.0 * fractalNoise(u * 10, v * 10, seed, 4) + 8.0 * std::abs(v - 0.5);
  if (kind == "seabed") return 85.0 + 55.0 * fractalNoise(u * 4, v * 4, seed, 5) + 40.0 * std::sin(6.0 * u + 2.0 * v);
  if (kind == "plain") return 5.0;
  throw InputError("erosion.terrain.initial",
                   "'" + kind + "' is not a height field (known: mountains, slope, seabed, plain, island)");
}

// Per-voxel builder: density of voxel (i, j, k) and its hardness.
template <class F>
VoxelBlock fill(int nx, int ny, int nz, double voxel, F&& f) {
  Grid3Geometry g{nx, ny, nz, Vec3(0.0), voxel};
  VoxelBlock b{Grid3<float>(g, 0.0f), Grid3<float>(g, 1.0f)};
  tbb::parallel_for(tbb::blocked_range<int>(0, nz), [&](const tbb::blocked_range<int>& ks) {
    for (int k = ks.begin(); k != ks.end(); ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const Vec3 p = g.position(i, j, k);
          float hardness = 1.0f;
          b.density(i, j, k) = static_cast<float>(std::clamp(f(p, hardness), 0.0, 1.0));
          b.hardness(i, j, k) = hardness;
        }
  });
  return b;
}

// Density of a voxel of size `voxel` centred at height z under a surface at height h.
double below(double z, double h, double voxel);

// Ground under a surface h(x, y): the height is computed once per column.
template <class H>
VoxelBlock fillUnder(int nx, int ny, int nz, double voxel, H&& height) {
  Grid3Geometry g{nx, ny, nz, Vec3(0.0), voxel};
  VoxelBlock b{Grid3<float>(g, 0.0f), Grid3<float>(g, 1.0f)};
  tbb::parallel_for(tbb::blocked_range<int>(0, ny), [&](const tbb::blocked_range<int>& rows) {
    for (int j = rows.begin(); j != rows.end(); ++j)
      for (int i = 0; i < nx; ++i) {
        const Vec3 p = g.position(i, j, 0);
        const double h = height(p.x, p.y);
        for (int k = 0; k < nz; ++k) b.density(i, j, k) = static_cast<float>(below(k * voxel, h, voxel));
      }
  });
  return b;
}

double below(double z, double h, double voxel) { return std::clamp((h - z) / voxel + 0.5, 0.0, 1.0); }

void checkSize(int nx, int ny, int nz, double cell) {
  const int side = limits::kMaxGridSide;
  if (nx < 2 || ny < 2 || nz < 1 || nx > side || ny > side || nz > side)
    throw InputError("erosion.terrain.cells", "each side must be in [2, " + std::to_string(side) + "], got [" +
                                                  std::to_string(nx) + ", " + std::to_string(ny) + ", " + std::to_string(nz) +
                                                  "]");
  if (double(nx) * ny * nz > limits::kMaxVoxels)
    throw InputError("erosion.terrain.cells", "too many voxels (" + valueText(double(nx) * ny * nz) + "), at most 2^27");
  limits::requireLength(cell, "erosion.terrain.cell_size");
}

}  // namespace

std::vector<std::string> heightFieldKinds() { return {"mountains", "slope", "seabed", "plain"}; }

std::vector<std::string> voxelKinds() {
  return {"cliff", "volcano", "tunnel", "columns", "valley", "limestone", "mountains", "slope", "seabed", "plain"};
}

Grid<float> initialHeightField(const std::string& kind, int nx, int ny, double cell, std::uint64_t seed) {
  checkSize(nx, ny, 1, cell);
  heightAt(kind, 0, 0, 1, seed);  // rejects unknown kinds before any work
  GridGeometry g{nx, ny, {0.0, 0.0}, {cell, cell}};
  Grid<float> h(g);
  const double extent = std::max(nx, ny) * cell;
  tbb::parallel_for(tbb::blocked_range<int>(0, ny), [&](const tbb::blocked_range<int>& rows) {
    for (int j = rows.begin(); j != rows.end(); ++j)
      for (int i = 0; i < nx; ++i) h(i, j) = static_cast<float>(heightAt(kind, i * cell, j * cell, extent, seed));
  });
  return h;
}

VoxelBlock initialVoxels(const std::string& kind, int nx, int ny, int nz, double voxel, std::uint64_t seed) {
  checkSize(nx, ny, nz, voxel);
  const double X = nx * voxel, Y = ny * voxel, Z = nz * voxel;
  if (kind == "cliff")  // land up to 0.8 Z for x < 0.55 X, a cliff, a sea floor at 0.1 Z
    return fill(nx, ny, nz, voxel, [&](const Vec3& p, float&) {
      const double wobble = 0.03 * X * fractalNoise(p.y / Y * 4, 0.5, seed, 3);
      const double h = p.x < 0.55 * X + wobble ? 0.8 * Z : 0.1 * Z;
      return below(p.z, h, voxel);
    });
  if (kind == "volcano")
    return fill(nx, ny, nz, voxel, [&](const Vec3& p, float&) {
      const double r = std::hypot(p.x - 0.5 * X, p.y - 0.5 * Y) / (0.5 * std::min(X, Y));
      const double cone = 0.75 * Z * std::max(0.0, 1.0 - r) + 0.05 * Z;
      const double crater = r < 0.12 ? 0.25 * Z * (1.0 - r / 0.12) : 0.0;
      return below(p.z, cone - crater, voxel);
    });
  if (kind == "tunnel")  // a block up to 0.8 Z with a crack along X, open at x = 0, descending from 0.7 Z to 0.1 Z
    return fill(nx, ny, nz, voxel, [&](const Vec3& p, float&) {
      const double crackZ = 0.7 * Z - 0.6 * Z * p.x / X;
      const bool crack = std::abs(p.z - crackZ) < 1.5 * voxel && std::abs(p.y - 0.5 * Y) < 1.5 * voxel;
      return crack ? 0.0 : below(p.z, 0.8 * Z, voxel);
    });
  if (kind == "columns")  // sand floor at 0.1 Z and four hard rock columns
    return fill(nx, ny, nz, voxel, [&](const Vec3& p, float& hardness) {
      const double cx[4] = {0.3, 0.7, 0.35, 0.65}, cy[4] = {0.3, 0.35, 0.7, 0.65};
      for (int c = 0; c < 4; ++c)
        if (std::hypot(p.x - cx[c] * X, p.y - cy[c] * Y) < 0.07 * X && p.z < 0.6 * Z) {
          hardness = 3.0f;
          return 1.0;
        }
      return below(p.z, 0.1 * Z, voxel);
    });
  if (kind == "valley")  // mountain sides and a river valley along Y in the middle
    return fillUnder(nx, ny, nz, voxel, [&](double x, double y) {
      const double d = std::abs(x - 0.5 * X) / (0.5 * X);
      return 0.15 * Z + 0.7 * Z * d * d * (0.75 + 0.25 * fractalNoise(x / X * 6, y / Y * 6, seed, 4));
    });
  if (kind == "limestone")  // a block up to 0.9 Z, open face at x < 3 voxels, a soft layer at 0.5-0.6 Z
    return fill(nx, ny, nz, voxel, [&](const Vec3& p, float& hardness) {
      if (p.x < 3.0 * voxel) return 0.0;
      hardness = (p.z > 0.5 * Z && p.z < 0.6 * Z) ? 0.25f : 4.0f;
      return below(p.z, 0.9 * Z, voxel);
    });
  const double extent = std::max(X, Y);
  heightAt(kind, 0, 0, 1, seed);  // known height-field kinds only
  return fillUnder(nx, ny, nz, voxel, [&](double x, double y) { return heightAt(kind, x, y, extent, seed); });
}

}  // namespace Atoll::erosion
