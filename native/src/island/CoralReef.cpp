#include "atoll/island/CoralReef.h"

#include <algorithm>
#include <cmath>

namespace Atoll::island {
namespace {

constexpr double kRamp = 0.15;  // width of the presence ramps, in x~ units

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

}  // namespace

double smoothMax(double a, double b, double k) {
  const double d = b - a;
  const double e = -k * d;
  if (e > 700.0) return a;  // exp would overflow: the sigmoid is 0
  return a + d / (1.0 + std::exp(e));
}

CoralReef::CoralReef(const CoralParams& p, double waterLevel)
    : levelEnd_(3.0 + p.crestStart), smoothness_(p.smoothness), enabled_(p.enabled) {
  const double L = waterLevel;
  // Landmarks in x~ (eq. 2.1): beach ring = 2, lagoon ring = 3, reef ring = 4, abyss ring = 5.
  height_ = PiecewiseLinear({2.0, 3.0, 3.0 + p.crestStart, 4.0, 5.0},
                            {L - p.lagoonDepth, L - p.backReefDepth, L - p.crestDepth, L - p.crestDepth, L - p.photicDepth});
}

double CoralReef::presence(double xt) const {
  if (!enabled_) return 0.0;
  return smoothstep(2.0, 2.0 + kRamp, xt) * (1.0 - smoothstep(5.0 - kRamp, 5.0, xt));
}

double CoralReef::levelling(double xt) const { return 1.0 - smoothstep(levelEnd_ - kRamp, levelEnd_, xt); }

double CoralReef::blend(double subsided, double xt) const {
  const double w = presence(xt);
  if (w <= 0.0) return subsided;
  const double target = height(xt);
  const double grown = smoothMax(subsided, target, smoothness_);
  return subsided + w * (grown + levelling(xt) * (target - grown) - subsided);
}

}  // namespace Atoll::island
