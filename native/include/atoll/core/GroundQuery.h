#pragma once
/// @file GroundQuery.h
/// @brief What a flow, an emitter or a fluid solver may ask of the ground, whatever represents
/// it: its bounds, whether a point is inside, where a segment enters it, its normal, its hardness.
#include <optional>

#include "atoll/core/Vec3.h"

namespace Atoll {

/// @brief Where a segment first enters the ground.
struct GroundHit {
  Vec3 point;    ///< first point of the segment inside (or on) the ground [m]
  Vec3 normal;   ///< unit outward normal of the ground there
  double t = 0;  ///< fraction of the segment travelled, in [0, 1]
};

/// @brief A read-only view of the ground. Implementations must be safe to query from many
/// threads at once while nobody changes them.
class GroundQuery {
 public:
  virtual ~GroundQuery() = default;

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
};

}  // namespace Atoll
