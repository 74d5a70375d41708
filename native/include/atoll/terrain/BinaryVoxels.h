#pragma once
/// @file BinaryVoxels.h
/// @brief Binary (occupancy) voxel grids as erodible terrains (thesis §5.5.4, eq. 5.16): voxels
/// count erosion and deposition hits and flip when the count passes a critical value.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "atoll/core/Grid3.h"
#include "atoll/terrain/DensityVoxels.h"
#include "atoll/terrain/ErodibleTerrain.h"

namespace Atoll::terrain {

/// @brief How hits turn into flips (eq. 5.16).
struct BinaryVoxelParams {
  /// @brief alpha: hit counts per voxel volume of change. A voxel's share df [m^3] of a change
  /// (eq. 5.15) gives floor(alpha * |df| / voxelVolume) counts. With alpha == criticalHits a
  /// voxel flips after about one voxel volume of change, so matter is conserved on average
  /// (minus what the floor truncates). Default 100: a change of a tenth of a voxel gives 10.
  double hitsPerVoxel = 100.0;
  /// @brief C: a ground voxel becomes background when its count exceeds C (times its hardness),
  /// a background voxel becomes ground when its count falls below -C (times its hardness). > 0.
  std::int32_t criticalHits = 100;
};

/// @brief A dense occupancy-voxel terrain: voxel (i, j, k), the cube of edge voxelSize centred
/// at occupancy.geometry().position(i, j, k), is ground (1) or background (0), and keeps a signed
/// hit counter.
///
/// applyChange: every voxel of the eq. 5.15 ball (centre distance < R, at least the voxel
/// containing the centre) gets n = floor(alpha * |volume| * w / sum(w) / voxelVolume) counts,
/// added for removal (volume < 0) and subtracted for deposition. A ground voxel counts only
/// erosion (its counter stays >= 0: deposition there heals earlier erosion), a background voxel
/// only deposition (counter <= 0). A ground voxel whose counter exceeds C * hardness becomes
/// background, a background voxel whose counter falls below -C * hardness becomes ground; a
/// flipped voxel's counter restarts at 0. The returned volume is (voxels that became ground -
/// voxels that became background) * voxelVolume: binary voxels change matter in whole voxels
/// and do not conserve the requested volume exactly (a change may flip nothing, or more).
///
/// inside(p): the occupancy of the voxel containing p (false outside the grid). intersect: 3D
/// DDA voxel traversal of the segment clipped to the box; the hit point is where the segment
/// enters the first ground voxel (nudged 1e-6 voxel inside). normal: minus the occupancy
/// gradient over the 3 x 3 x 3 neighbourhood of the voxel (edges replicated), normalised, +Z
/// where it vanishes.
///
/// hardness(p): the lowest hardness of the ground voxels of p's trilinear stencil (the voxel
/// containing p if none is ground), 1 without a hardness grid. Note that the hardness also
/// multiplies C here, so a simulation that divides its rate by hardness() slows hard voxels
/// twice.
///
/// Bounds: the box of the voxel cubes.
class BinaryVoxels final : public ErodibleTerrain {
 public:
  /// @brief Takes occupancy (any non-zero value is ground) and an optional hardness grid.
  /// @throws InputError on an empty grid, a non-positive or non-finite voxel size, a non-finite
  ///         origin, bad params (alpha not positive and finite, C <= 0) or a bad hardness grid.
  explicit BinaryVoxels(Grid3<std::uint8_t> occupancy, BinaryVoxelParams params = {},
                        std::optional<Grid3<float>> hardness = std::nullopt);

  double contactVolume(double radius) const override { return sphereVolume(radius); }
  Box3 bounds() const override { return lattice_.box(); }
  /// @brief Occupancy of the voxel containing p.
  bool inside(const Vec3& p) const override;
  std::optional<GroundHit> intersect(const Vec3& a, const Vec3& b) const override;
  Vec3 normal(const Vec3& p) const override;
  double hardness(const Vec3& p) const override;
  /// @brief Adds hit counts around `center` and flips voxels (eq. 5.16); returns the signed
  /// volume of the voxels that flipped [m^3] (positive: became ground).
  /// @throws InputError on a non-finite centre or volume or a non-positive radius.
  double applyChange(const Vec3& center, double radius, double volume) override;
  /// @brief Matter within the change kernel around `center` [m^3] (see ErodibleTerrain).
  double matterNear(const Vec3& center, double radius, const Vec3& normal) const override;
  /// @brief radius + one voxel along every axis (the ball's centre snaps to a quarter voxel).
  Vec3 changeReach(double radius) const override { return Vec3(radius + lattice_.geometry().voxelSize); }
  /// @brief Ground voxels * voxelVolume [m^3].
  double matterVolume() const override { return double(groundCount_) * lattice_.voxelVolume(); }
  std::string name() const override { return "binary voxels"; }
  TerrainState state(const Grid3Geometry& voxels) const override;

  /// @brief Per-voxel occupancy (1 ground, 0 background).
  const Grid3<std::uint8_t>& occupancy() const { return occupancy_; }
  /// @brief Per-voxel hit counters (>= 0 on ground voxels, <= 0 on background voxels).
  const Grid3<std::int32_t>& hits() const { return hits_; }
  /// @brief The flip parameters.
  const BinaryVoxelParams& params() const { return params_; }
  /// @brief The hardness grid, if one was given.
  const std::optional<Grid3<float>>& hardnessGrid() const { return hardness_; }
  /// @brief Number of ground voxels.
  std::size_t groundCount() const { return static_cast<std::size_t>(groundCount_); }
  /// @brief Volume of one voxel [m^3].
  double voxelVolume() const { return lattice_.voxelVolume(); }
  /// @brief The shared voxel arithmetic.
  const VoxelLattice& lattice() const { return lattice_; }
  /// @brief Unit normal of the ground at voxel (i, j, k) (see the class comment).
  Vec3 voxelNormal(int i, int j, int k) const;

 private:
  Grid3<std::uint8_t> occupancy_;
  Grid3<std::int32_t> hits_;
  BinaryVoxelParams params_;
  std::optional<Grid3<float>> hardness_;
  VoxelLattice lattice_;
  alignas(8) std::int64_t groundCount_ = 0;  // changed through atomic_ref: changes in disjoint tiles run concurrently
};

}  // namespace Atoll::terrain
