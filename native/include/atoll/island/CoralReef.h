#pragma once
/// @file CoralReef.h
/// @brief Subsidence (eq. 2.6), the coral height field and the smooth-max blend (eq. 2.7).
#include "atoll/core/PiecewiseLinear.h"
#include "atoll/island/IslandSketch.h"

namespace Atoll::island {

/// @brief eq. 2.6 about the water level L: h_subsid = L + (1 - lambda) (h0 - L).
/// With L = 0 this is the thesis' (1 - lambda) h0; the drawn coastline stays where it is drawn.
inline double subside(double h0, double lambda, double waterLevel) { return waterLevel + (1.0 - lambda) * (h0 - waterLevel); }

/// @brief eq. 2.7: smax(a, b, k) = a + (b - a) / (1 + exp(-k (b - a))). Tends to max(a, b) as k grows.
double smoothMax(double a, double b, double k);

/// @brief The coral feature height field h_coral(x~), kept up near the water level whatever
/// the subsidence, and where corals grow at all (presence in [0, 1]).
class CoralReef {
 public:
  CoralReef() = default;
  CoralReef(const CoralParams& params, double waterLevel);

  /// @brief h_coral at parametric distance x~ [m]: lagoon floor, back reef, crest, then the
  /// fore reef sloping from the crest down to the photic depth at the abyss ring.
  double height(double xtilde) const { return height_(xtilde); }
  /// @brief 1 inside the coral bands (lagoon to fore reef), 0 on land and in the abyss,
  /// with short smooth ramps (no growth deeper than the photic depth).
  double presence(double xtilde) const;
  /// @brief 1 in the lagoon and on the back reef, where the floor lies at its depth whatever the
  /// sunken ground (raised by coral and sand where the ground is deeper, dissolved where it is
  /// shallower), falling smoothly to 0 at the crest start (x~ = 3 + crest_start).
  double levelling(double xtilde) const;
  /// @brief Final height: a + presence * (g + levelling * (h_coral - g) - a), with
  /// g = smax(a, h_coral, k) (eq. 2.7): coral only builds up on the crest and the fore reef, and
  /// the lagoon and back reef lie at their depths (docs/island.md, "Lagoon floors").
  double blend(double subsided, double xtilde) const;

 private:
  PiecewiseLinear height_;
  double levelEnd_ = 3.6;
  double smoothness_ = 1.0;
  bool enabled_ = true;
};

}  // namespace Atoll::island
