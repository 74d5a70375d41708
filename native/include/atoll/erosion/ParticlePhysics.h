#pragma once
/// @file ParticlePhysics.h
/// @brief The closed forms of thesis §5.4 for one particle: buoyancy, settling, shear stress,
/// detachment, deposition and bounces. Pure functions, tested against the equations.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "atoll/core/BallVolume.h"
#include "atoll/core/Vec3.h"
#include "atoll/erosion/ErosionParams.h"

namespace Atoll::erosion {

using Atoll::halfSphereVolume;
using Atoll::sphereVolume;

/// @brief eq. 5.7 divided by the particle's mass: gravity plus buoyancy, a = g (rho_p - rho_f) / rho_p.
/// Negative (downwards) when the particle is denser than the fluid [m/s^2, along +Z].
inline double buoyantAcceleration(double gravity, double particleDensity, double fluidDensity) {
  return -gravity * (particleDensity - fluidDensity) / particleDensity;
}

/// @brief Richardson-Zaki hindered settling factor f(C) = 1 - (C / C_max)^n, n = 5 (eq. 5.9).
inline double hinderedSettling(double load, double capacity, double exponent = 5.0) {
  if (capacity <= 0.0) return 0.0;
  const double c = std::clamp(load / capacity, 0.0, 1.0);
  if (exponent == 5.0) return 1.0 - c * c * c * c * c;  // the thesis' n, without pow on every step
  return 1.0 - std::pow(c, exponent);
}

/// @brief Stokes' settling velocity along Z (eq. 5.9): w_s = 2/9 g r^2 (rho_p - rho_f) / mu f(C),
/// negative (downwards) for grains denser than the fluid [m/s].
inline double settlingVelocity(double gravity, double grainRadius, double particleDensity, double fluidDensity, double viscosity,
                               double hindrance) {
  return -2.0 / 9.0 * gravity * grainRadius * grainRadius * (particleDensity - fluidDensity) / viscosity * hindrance;
}

/// @brief Shear stress of eq. 5.3: tau = K theta^n with theta = v_rel / l, K = 1.
inline double shearStress(double relativeSpeed, double length, double exponent) {
  if (relativeSpeed <= 0.0 || length <= 0.0) return 0.0;
  if (exponent == 0.5) return std::sqrt(relativeSpeed / length);  // the thesis' shear-thinning n = 1/2
  return std::pow(relativeSpeed / length, exponent);
}

/// @brief Erosion rate of eq. 5.4 with a = 1: epsilon = K_eps max(0, tau - tau_c hardness) / hardness.
inline double erosionRate(double erosionFactor, double tau, double criticalShear, double hardness) {
  const double h = std::max(hardness, 1e-12);
  return erosionFactor * std::max(0.0, tau - criticalShear * h) / h;
}

/// @brief Bounce (§5.4.3): the normal part of the velocity is reversed and scaled by the
/// coefficient of restitution, the tangential part is kept.
inline Vec3 bounce(const Vec3& v, const Vec3& normal, double restitution) {
  const double vn = glm::dot(v, normal);
  if (vn >= 0.0) return v;
  const Vec3 normalPart = normal * vn;
  return (v - normalPart) - normalPart * restitution;
}

}  // namespace Atoll::erosion
