#pragma once
/// @file ErodibleTerrain.h
/// @brief The small interface particle erosion needs from any terrain representation (thesis
/// §5.5): intersect a segment with the ground, give the normal there, add or remove matter in a
/// ball. Height fields, layered stacks, density and binary voxels and implicit terrains implement it.
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "atoll/core/BallVolume.h"
#include "atoll/core/Grid.h"
#include "atoll/core/Grid3.h"
#include "atoll/core/GroundQuery.h"
#include "atoll/core/TriangleMesh.h"
#include "atoll/core/Vec3.h"

namespace Atoll::terrain {

using Atoll::GroundHit;

/// @brief What a terrain holds after a run, as plain grids and meshes: 2.5D representations fill
/// the height grids, volumetric ones the voxel grids, the mesh representation the mesh.
struct TerrainState {
  std::optional<Grid<float>> height;            ///< final heights [m]
  std::optional<Grid<float>> erosion;           ///< height removed per sample [m]
  std::optional<Grid<float>> deposition;        ///< height added per sample [m]
  std::optional<Grid3<float>> density;          ///< final density per voxel [0, 1]
  std::optional<Grid3<float>> voxelErosion;     ///< density removed per voxel [0, 1]
  std::optional<Grid3<float>> voxelDeposition;  ///< density added per voxel [0, 1]
  std::optional<Grid3<float>> voxelMaterial;    ///< hardness per voxel (1 = reference rock)
  std::optional<TriangleMesh> mesh;             ///< the ground surface, for surface representations
  std::vector<float> vertexErosion;             ///< per vertex of `mesh`: how far it moved in [m]
  std::vector<float> vertexDeposition;          ///< per vertex of `mesh`: how far it moved out [m]
};

/// @brief A terrain that particles can hit and erode: the ground query (core/GroundQuery.h) that
/// emitters, flows and fluids read, and the erodible part. Implementations must be safe to query
/// (intersect, normal, inside, hardness, matterNear) from many threads at once while nobody
/// changes them. Changes (applyChange) are made between batches of queries, in a fixed order:
/// one at a time, or, where changeReach() is finite, concurrently for changes whose centres lie
/// in tiles more than 2 * changeReach apart (they touch disjoint data).
class ErodibleTerrain : public GroundQuery {
 public:
  /// @brief The matter a contact of a particle of `radius` can reach [m^3]: its capacity is a
  /// fraction of it (eq. 5.5). Surface representations (height fields, stacks, meshes) have
  /// ground on one side of a contact only: the half ball, 2/3 pi R^3; volumetric ones (voxels,
  /// implicit) the whole ball, 4/3 pi R^3.
  virtual double contactVolume(double radius) const = 0;
  /// @brief Matter a change at `center` within `radius` could remove right now [m^3]: the
  /// simulation detaches no more than this at a contact (eq. 5.5 takes "the material contained
  /// in the half sphere"). `normal`: the ground's outward unit normal there (the contact's).
  /// Default: unlimited.
  virtual double matterNear(const Vec3& /*center*/, double /*radius*/, const Vec3& /*normal*/) const {
    return std::numeric_limits<double>::infinity();
  }
  /// @brief Adds (volume > 0, deposition) or removes (volume < 0, detachment) matter around
  /// `center` within `radius`, with the representation's kernel (eq. 5.11, 5.12, 5.13, 5.15, 5.16).
  /// @return the volume actually added (negative: removed) [m^3]; it equals `volume` unless the
  /// representation runs out of matter or room (then less), or does not conserve matter
  /// (binary voxels: the change is in whole voxels).
  virtual double applyChange(const Vec3& center, double radius, double volume) = 0;
  // The optional tiling protocol: representations whose changes touch bounded data say how far
  // (changeReach), so that changes in distant tiles run concurrently.
  /// @brief How far from its centre a change of `radius` may touch the terrain, along X, Y and
  /// Z [m]. applyChange may run concurrently on changes whose reaches are disjoint along an
  /// axis where the reach is finite. Infinite along every axis (the default): changes share
  /// state and are applied one at a time.
  virtual Vec3 changeReach(double /*radius*/) const { return Vec3(std::numeric_limits<double>::infinity()); }
  /// @brief Called once after each batch of changes, before queries resume (e.g. to refit a
  /// ray-tracing BVH). Default: nothing.
  virtual void changesApplied() {}
  /// @brief Total volume of ground matter [m^3] (for the mass balance of a run).
  virtual double matterVolume() const = 0;
  /// @brief Short name for reports ("height field", "density voxels", ...).
  virtual std::string name() const = 0;
  /// @brief The terrain as plain grids or a mesh; volumetric results are sampled on `voxels`
  /// where the representation has no grid of its own (implicit terrains).
  virtual TerrainState state(const Grid3Geometry& voxels) const = 0;
};

}  // namespace Atoll::terrain
