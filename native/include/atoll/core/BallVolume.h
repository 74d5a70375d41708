#pragma once
/// @file BallVolume.h
/// @brief Volumes of the balls and half balls particles touch the ground with (thesis §5.4).
#include <numbers>

namespace Atoll {

/// @brief Volume of a sphere of radius r [m^3].
inline double sphereVolume(double r) { return 4.0 / 3.0 * std::numbers::pi * r * r * r; }
/// @brief Volume of a half sphere of radius r: the 2.5D erosion volume V_2.5D [m^3].
inline double halfSphereVolume(double r) { return 2.0 / 3.0 * std::numbers::pi * r * r * r; }

}  // namespace Atoll
