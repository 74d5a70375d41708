#pragma once
/// @file MeanderFlow.h
/// @brief The analytic meander field of Table 5.1: a flow that swings sideways along X.
#include <cmath>
#include <string>

#include "atoll/core/Error.h"
#include "atoll/flow/FlowField.h"

namespace Atoll::flow {

/// @brief The meander field of Table 5.1, footnote 1: v(p) = speed * (0, sin(wavenumber * x), 0).
/// The thesis writes (0, sin(p_x), 0): wavenumber 1 [1/m] and speed 1 [m/s].
class MeanderFlow final : public FlowField {
 public:
  /// @param wavenumber k [1/m] (wavelength 2 pi / k), finite.
  /// @param speed peak lateral speed [m/s], finite.
  /// @throws InputError for non-finite values.
  explicit MeanderFlow(double wavenumber = 1.0, double speed = 1.0) : wavenumber_(wavenumber), speed_(speed) {
    if (!std::isfinite(wavenumber)) throw InputError("wavenumber", "must be finite, got " + std::to_string(wavenumber));
    if (!std::isfinite(speed)) throw InputError("speed", "must be finite, got " + std::to_string(speed));
  }
  Vec3 velocity(const Vec3& p) const override { return Vec3(0.0, speed_ * std::sin(wavenumber_ * p.x), 0.0); }
  double wavenumber() const { return wavenumber_; }
  double speed() const { return speed_; }

 private:
  double wavenumber_, speed_;
};

}  // namespace Atoll::flow
