#pragma once
/// @file DensityVoxels.h
/// @brief Density voxel grids as erodible terrains (thesis §5.5.4, eq. 5.15).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "atoll/core/Grid3.h"
#include "atoll/core/Vec3.h"
#include "atoll/terrain/ErodibleTerrain.h"
#include "atoll/terrain/VoxelLattice.h"

namespace Atoll::terrain {

/// @brief A dense density-voxel terrain: per voxel the fraction of the voxel that is ground, in
/// [0, 1]. (The thesis' f in [-1, 1], full at 1 and empty at -1, maps linearly: density =
/// (f + 1) / 2, so its surface f = 0 is density 0.5.) Voxel (i, j, k) is the cube of edge
/// voxelSize centred at density.geometry().position(i, j, k); values between centres are
/// trilinear (clamped to the edge values within half a voxel of the box's faces).
///
/// inside(p): trilinear density > 0.5. intersect: marches the segment (clipped to bounds()) in
/// steps of at most half a voxel along each axis and refines the 0.5 crossing (Illinois regula
/// falsi, a safeguarded bisection) to 1e-4 voxel along the segment or a density within 1e-6.
/// normal: -grad density (central differences one voxel apart), normalised, +Z where flat.
///
/// applyChange (eq. 5.15): the voxels whose centres lie within R of the centre (at least the
/// voxel containing it) get the density change volume * w / sum(w) / voxelVolume, w = 1 - d/R.
/// Deposition: a voxel pushed above 1 passes its excess to the voxel above, and so on upwards;
/// excess leaving the top of the grid is not applied. Removal: a voxel cannot go below 0; the
/// shortfall is taken from the other voxels of the ball that still hold matter, first in
/// proportion to weight * density, then (if still short) to density; what the ball lacks is not
/// applied. With a hardness grid, removal weights are w / hardness (the softest material goes
/// first, e.g. karst dissolution); the total removed is unchanged. Densities are float; the
/// returned volume is computed from the stored floats, so it equals the change of
/// matterVolume() to double precision.
///
/// hardness(p): the lowest hardness among the non-empty voxels of p's trilinear stencil (the
/// voxel containing p if all are empty), 1 without a hardness grid.
///
/// Bounds: the box of the voxel cubes.
class DensityVoxels final : public ErodibleTerrain {
 public:
  /// @brief Takes densities in [0, 1] and an optional hardness grid (same geometry, values > 0).
  /// @throws InputError on an empty grid, a non-positive or non-finite voxel size, a non-finite
  ///         origin, a density outside [0, 1] or NaN, a bad hardness grid.
  explicit DensityVoxels(Grid3<float> density, std::optional<Grid3<float>> hardness = std::nullopt);

  double contactVolume(double radius) const override { return sphereVolume(radius); }
  Box3 bounds() const override { return lattice_.box(); }
  /// @brief Trilinear density > 0.5.
  bool inside(const Vec3& p) const override { return densityAt(p) > 0.5; }
  std::optional<GroundHit> intersect(const Vec3& a, const Vec3& b) const override;
  Vec3 normal(const Vec3& p) const override;
  double hardness(const Vec3& p) const override;
  /// @brief Adds (volume > 0) or removes (volume < 0) matter [m^3] with eq. 5.15's weights;
  /// returns the volume actually added (negative: removed) [m^3].
  /// @throws InputError on a non-finite centre or volume or a non-positive radius.
  double applyChange(const Vec3& center, double radius, double volume) override;
  /// @brief Matter within the change kernel around `center` [m^3] (see ErodibleTerrain).
  double matterNear(const Vec3& center, double radius, const Vec3& normal) const override;
  /// @brief radius + one voxel along X and Y (the ball's centre snaps to a quarter voxel);
  /// unbounded along Z (excess density moves up its column).
  Vec3 changeReach(double radius) const override {
    const double r = radius + lattice_.geometry().voxelSize;
    return Vec3(r, r, std::numeric_limits<double>::infinity());
  }
  /// @brief Sum of density * voxelVolume [m^3].
  double matterVolume() const override;
  std::string name() const override { return "density voxels"; }
  TerrainState state(const Grid3Geometry& voxels) const override;

  /// @brief Trilinear density at p [0, 1] (inline, clamped to the grid's edges).
  double densityAt(const Vec3& p) const { return lattice_.trilinear(density_.data(), p); }
  /// @brief Per-voxel densities [0, 1].
  const Grid3<float>& density() const { return density_; }
  /// @brief Per voxel, the density removed so far (fraction of the voxel) [1], >= 0.
  const Grid3<float>& erosion() const { return erosion_; }
  /// @brief Per voxel, the density added so far, pushed excess included (fraction of the voxel) [1], >= 0.
  const Grid3<float>& deposition() const { return deposition_; }
  /// @brief The hardness grid, if one was given.
  const std::optional<Grid3<float>>& hardnessGrid() const { return hardness_; }
  /// @brief Volume of one voxel [m^3].
  double voxelVolume() const { return lattice_.voxelVolume(); }
  /// @brief The shared voxel arithmetic.
  const VoxelLattice& lattice() const { return lattice_; }

 private:
  double removeFromBall(std::vector<VoxelWeight>& ball, double amount);  // [density units], returns what was removed

  Grid3<float> density_;
  std::optional<Grid3<float>> hardness_;
  Grid3<float> erosion_, deposition_;
  VoxelLattice lattice_;
};

}  // namespace Atoll::terrain
