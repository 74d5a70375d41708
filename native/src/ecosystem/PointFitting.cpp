/// @file PointFitting.cpp
/// @brief A point skeleton climbs the skeleton fitting function Γ to a local maximum.
#include <cmath>

#include "atoll/core/Error.h"
#include "atoll/ecosystem/SkeletonFitting.h"

namespace Atoll::ecosystem {

FitReport fitPoint(Vec2& point, const FieldSampler& gamma, const FitSettings& settings) {
  if (!isFinite(point)) throw InputError("point", "must be finite");
  if (settings.iterations < 0)
    throw InputError("settings.iterations", "must be >= 0, got " + std::to_string(settings.iterations));
  if (!(settings.step >= 0.0) || !std::isfinite(settings.step))
    throw InputError("settings.step", "must be >= 0 and finite, got " + valueText(settings.step));
  if (!(settings.tolerance > 0.0) || !std::isfinite(settings.tolerance))
    throw InputError("settings.tolerance", "must be > 0 and finite, got " + valueText(settings.tolerance));

  const double cell = gamma.cell(), maxStep = settings.step > 0.0 ? settings.step : cell;
  const double smallest = settings.tolerance * cell;
  FitReport report;
  Vec2 p = gamma.clamp(point);
  double tau = maxStep;
  for (int it = 0; it < settings.iterations && !report.converged; ++it) {
    report.iterations = it + 1;
    const Vec2 g = gamma.gradient(p);
    const double norm = length(g);
    if (!(norm > 0.0)) {
      report.converged = true;
      break;
    }
    const Vec2 direction = g * (1.0 / norm);
    while (true) {
      if (tau < smallest) {
        report.converged = true;
        break;
      }
      const Vec2 q = gamma.clamp(p + direction * tau);
      if (length(q - p) < smallest) {  // the bounds stop the climb
        report.converged = true;
        break;
      }
      if (dot(gamma.gradient(q), direction) > 0.0) {  // still uphill at the end of the step: keep it
        p = q;
        tau = std::min(1.5 * tau, maxStep);
        break;
      }
      tau *= 0.5;  // stepped over the ridge: try a shorter step
    }
  }
  point = p;
  report.energy = -gamma.value(p);
  return report;
}

}  // namespace Atoll::ecosystem
