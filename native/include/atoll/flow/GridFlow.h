#pragma once
/// @file GridFlow.h
/// @brief A velocity field given by a dense grid of samples (an imported VDB vector grid, a
/// StableFluids output), interpolated trilinearly.
#include "atoll/core/Grid3.h"
#include "atoll/flow/FlowField.h"

namespace Atoll::flow {

/// @brief What a GridFlow answers outside its samples.
enum class OutsideGrid {
  Zero,   ///< no flow outside the box of the samples
  Clamp,  ///< the value at the nearest border sample
};

/// @brief Trilinear interpolation of a dense grid of velocities [m/s]; sample (i, j, k) lies at
/// geometry.position(i, j, k). Exact on fields linear in x, y and z. Imported VDB vector grids
/// and StableFluids outputs become this.
class GridFlow final : public FlowField {
 public:
  /// @param velocities the samples [m/s], all finite; every size >= 1 (a size of 1 is constant
  /// along that axis), voxel size > 0.
  /// @throws InputError naming the field for empty sizes, a bad voxel size or non-finite values.
  explicit GridFlow(Grid3<Vec3> velocities, OutsideGrid outside = OutsideGrid::Clamp);
  Vec3 velocity(const Vec3& p) const override;
  const Grid3<Vec3>& grid() const { return grid_; }
  OutsideGrid outside() const { return outside_; }

 private:
  Grid3<Vec3> grid_;
  OutsideGrid outside_;
};

}  // namespace Atoll::flow
