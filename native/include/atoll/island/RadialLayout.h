#pragma once
/// @file RadialLayout.h
/// @brief The top-view sketch as ring radii r_i(theta) around the island centre, and the
/// piecewise parametric distance x~ of eq. 2.1.
#include <array>
#include <string>
#include <vector>

#include "atoll/core/Vec2.h"
#include "atoll/island/IslandSketch.h"

namespace Atoll::island {

/// @brief eq. 2.1 for given boundary radii R_1..R_n (R_0 = 0 is the centre):
/// x~ = i + (r - R_i) / (R_{i+1} - R_i); beyond R_n the last band's width continues.
double piecewiseDistance(double r, const double* radii, int n);

/// @brief Ring radii sampled at uniform angles around the centre; answers r_i(theta) and x~(p).
class RadialLayout {
 public:
  /// @brief Angular samples per ring.
  static constexpr int kAngles = 2048;

  /// @brief Turns hand-drawn rings into radial functions. Throws InputError naming the ring
  /// ("island.rings[k] ('name')") when a ring is open, degenerate, does not contain the
  /// centre, or crosses / lies inside the previous ring.
  static RadialLayout fromRings(const std::array<RingStroke, kRingCount>& rings, Vec2 center);

  /// @brief Area centroid of a closed polygon (either orientation) [m].
  static Vec2 centroid(const std::vector<Vec2>& polygon);

  Vec2 center() const { return center_; }
  /// @brief r_k(theta) [m] of ring k, linear between angular samples.
  double radius(int ring, double theta) const;
  /// @brief Mean radius of ring k over all angles [m].
  double meanRadius(int ring) const { return meanRadius_[static_cast<std::size_t>(ring)]; }
  /// @brief Largest radius of ring k [m].
  double maxRadius(int ring) const { return maxRadius_[static_cast<std::size_t>(ring)]; }
  /// @brief Piecewise parametric distance x~ at a world point (eq. 2.1).
  double xtilde(Vec2 p) const;

 private:
  Vec2 center_;
  std::vector<double> table_;  // kAngles x kRingCount, angle-major
  std::array<double, kRingCount> meanRadius_{};
  std::array<double, kRingCount> maxRadius_{};
};

}  // namespace Atoll::island
