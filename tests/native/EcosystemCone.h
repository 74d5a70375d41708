#pragma once
// The cone island the ecosystem's tests grow corals on: H = 60 - 0.25 r [m] on 81 x 81 samples
// of 10 m, its summit at (400, 400); where a depth lies on it, in closed form.
#include "atoll/core/Grid.h"
#include "atoll/core/Vec2.h"

namespace ecosystem_test {

constexpr double kCell = 10.0;
constexpr int kSide = 81;                     // 800 m square
constexpr double kTop = 60.0, kSlope = 0.25;  // H = 60 - 0.25 r [m]
inline const Atoll::Vec2 kCentre{400.0, 400.0};

inline Atoll::Grid<float> cone() {
  Atoll::Grid<float> h(Atoll::GridGeometry{kSide, kSide, {0.0, 0.0}, {kCell, kCell}});
  for (int j = 0; j < kSide; ++j) {
    for (int i = 0; i < kSide; ++i)
      h(i, j) = static_cast<float>(kTop - kSlope * Atoll::length(h.geometry().position(i, j) - kCentre));
  }
  return h;
}

// The radius where the cone is `depth` metres under water level L.
constexpr double ringRadius(double waterLevel, double depth) { return (kTop - (waterLevel - depth)) / kSlope; }

}  // namespace ecosystem_test
