#pragma once
/// @file ErodibleTerrain.h
/// @brief The small interface particle erosion needs from any terrain representation (thesis
/// §5.5): intersect a segment with the ground, give the normal there, add or remove matter in a
/// ball. Height fields, layered stacks, density and binary voxels and implicit terrains implement it.
#include <limits>
#include <optional>
#include <string>

#include "atoll/core/Vec3.h"

namespace Atoll::terrain {

/// @brief Where a segment first enters the ground.
struct GroundHit {
  Vec3 point;     ///< first point of the segment inside (or on) the ground [m]
  Vec3 normal;    ///< unit outward normal of the ground there
  double t = 0;   ///< fraction of the segment travelled, in [0, 1]
};

/// @brief A terrain that particles can hit and erode. Implementations must be safe to query
/// (intersect, normal, inside, hardness, matterNear) from many threads at once while nobody
/// changes them. Changes (applyChange) are made between batches of queries, in a fixed order:
/// one at a time, or, where changeReach() is finite, concurrently for changes whose centres lie
/// in tiles more than 2 * changeReach apart (they touch disjoint data).
class ErodibleTerrain {
public:
  virtual ~ErodibleTerrain() = default;

  /// @brief True for 2.5D representations (height fields, stacks): matter changes in a half
  /// sphere (V = 2/3 pi R^3); false for volumetric ones: the full sphere (V = 4/3 pi R^3).
  virtual bool isHeightBased() const = 0;
  /// @brief The region where the terrain is defined; particles leaving it are lost [m].
  virtual Box3 bounds() const = 0;
  /// @brief True if p is inside the ground.
  virtual bool inside(const Vec3& p) const = 0;
  /// @brief First entry of the segment a -> b into the ground, if any. `a` is outside.
  virtual std::optional<GroundHit> intersect(const Vec3& a, const Vec3& b) const = 0;
  /// @brief Unit outward ground normal near p.
  virtual Vec3 normal(const Vec3& p) const = 0;
  /// @brief Resistance of the ground material at p, a factor on the critical shear stress and
  /// a divisor of the erosion rate (1 = reference rock; larger = harder). Default 1.
  virtual double hardness(const Vec3& /*p*/) const { return 1.0; }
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
};

}  // namespace Atoll::terrain
