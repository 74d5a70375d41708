#pragma once
/// @file ErosionParams.h
/// @brief Parameters of particle erosion (thesis §5.4), with units. Presets are data
/// (presets/erosion/*.json) that fill these.
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace Atoll::erosion {

/// @brief A fluid the particles travel through.
struct Medium {
  double density = 1.0;       ///< rho_fluid [kg/m^3]: air 1, water 1000
  double viscosity = 1.8e-5;  ///< dynamic viscosity mu [Pa s]: air 1.8e-5, water 1e-3 (Stokes, eq. 5.9)
  double drag = 1.0;          ///< relaxation of the particle's own velocity towards the flow [1/s] (a raindrop: g / 10 m/s)
};

/// @brief Air above the water level.
inline Medium air() { return {1.0, 1.8e-5, 1.0}; }
/// @brief Water below the water level.
inline Medium water() { return {1000.0, 1.0e-3, 2.0}; }

/// @brief One erosion particle (§5.4.2-5.4.3).
struct ParticleParams {
  double radius = 1.0;            ///< R: radius of the (half-)sphere it erodes and deposits in [m]
  double radiusMax = 0.0;         ///< if > radius, each particle draws R uniformly in [radius, radiusMax] [m]
  double density = 1000.0;        ///< rho_particle [kg/m^3] (eq. 5.7, 5.9)
  double grainRadius = 1.0e-4;    ///< radius of the carried sediment grains, for Stokes' law (eq. 5.9) [m]
  double capacityFactor = 1.0;    ///< C_max = capacityFactor * V(R): most sediment volume it carries [1]
  double initialLoad = 0.0;       ///< sediment at emission, as a fraction of C_max [0, 1] (volcano: 0.1)
  double restitution = 0.5;       ///< coefficient of restitution on bounces [0, 1]
  double erosionFactor = 1.0;     ///< K_epsilon (eq. 5.4) [1]
  double depositionFactor = 1.0;  ///< omega (eq. 5.6) [1]
  double criticalShear = 0.0;     ///< tau_critical (eq. 5.4) [Pa-like, K = 1]
  double shearExponent = 0.5;     ///< n of tau = K theta^n (eq. 5.3)
  double flowCoupling = 1.0;      ///< alpha: how much the medium's velocity carries the particle (eq. 5.10) [0, 1]
};

/// @brief A whole erosion run.
struct ErosionParams {
  ParticleParams particle;
  Medium air = Atoll::erosion::air();
  Medium water = Atoll::erosion::water();
  double waterLevel = 0.0;          ///< L: water below, air above [m]
  double gravity = 9.81;            ///< |g| [m/s^2], pointing to -Z
  int particlesPerIteration = 100;  ///< #P (Table 5.1)
  int iterations = 10;              ///< #N (Table 5.1)
  double timeStep = 0.05;           ///< Verlet step [s]
  double contactTime = 0.05;        ///< the longest a ground contact lasts: an impact after a flight erodes and deposits
                                    ///< for this long, a particle sliding or skimming along the ground for as long as it
                                    ///< does (since its previous contact) [s]; what makes results converge as time_step -> 0
  double lifetime = 100.0;          ///< a particle still moving after this long is retired (its load stays in suspension) [s]
  int maxSteps = 100000;            ///< and after this many steps at most (a cap on work; lifetime / time_step normally decides)
  int maxBounces = 100000;          ///< ground contacts before a particle settles (a cap; the rest test normally decides)
  double restSpeed = 1e-2;          ///< a particle on the ground whose speed along it is below this settles [m/s]
  bool depositOnSettle = true;      ///< a settling particle lays down its load; false: it keeps it (dissolved matter, corrosion)
  std::uint64_t seed = 0;           ///< seed of every random draw (counter-based, per particle)
  int recordTrajectories = 0;       ///< record the paths of this many particles of each iteration
};

/// @brief Steps a particle of this run may take: lifetime / time_step, capped by max_steps.
inline int stepLimit(const ErosionParams& P) {
  const double steps = std::ceil(P.lifetime / P.timeStep - 1e-9);
  return static_cast<int>(std::min<double>(P.maxSteps, std::max(1.0, steps)));
}

/// @brief Ground contacts a particle of this run may make: max_bounces, and at most one per step.
inline int contactLimit(const ErosionParams& P) { return std::min(P.maxBounces, stepLimit(P)); }

}  // namespace Atoll::erosion
