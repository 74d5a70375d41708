#pragma once
/// @file Emitters.h
/// @brief The emitters of the thesis' scenes (§5.6): rain over an area (optionally weighted by a
/// mask), a river source, waves towards the coast, weathering just above the surface, particles
/// along a stroke. Each emission is a pure function of (seed, iteration, index): it draws only
/// from RandomStream(seed ^ salt, iteration, index), with a salt proper to each emitter kind so
/// that its draws never coincide with the particle's own stream. A position is valid when it lies
/// inside the terrain's bounds and outside the ground; an emitter that finds none in maxTries
/// draws returns invalidEmission() (position NaN), which the simulation skips.
#include <optional>
#include <vector>

#include "atoll/core/Grid.h"
#include "atoll/erosion/Emitter.h"

namespace Atoll::erosion {

/// @brief An emission the simulation must skip: position (NaN, NaN, NaN), velocity 0.
Emission invalidEmission();
/// @brief False for invalidEmission() (a NaN in the position).
bool isValidEmission(const Emission& e);

/// @brief A rectangle of the terrain plane [m], min < max on both axes.
struct AreaXY {
  Vec2 min;  ///< [m]
  Vec2 max;  ///< [m]
};

// ---------------------------------------------------------------------------------------------
/// @brief Parameters of RainEmitter.
struct RainEmitterParams {
  AreaXY area{{0.0, 0.0}, {1.0, 1.0}};  ///< where drops fall [m]
  std::optional<double> altitude;       ///< release height z [m]; unset: the top of the terrain's bounds
  Vec3 initialVelocity{0.0};            ///< v_0 [m/s]
  /// @brief Optional weights >= 0 over the plane [1]: sample (i, j) weighs the cell of its
  /// grid centred on it; drops fall with a density proportional to the weight (inverse CDF over
  /// the cells, uniform inside a cell), nowhere outside the mask. Must not be empty or all zero
  /// over the area.
  std::optional<Grid<float>> mask;
  int maxTries = 32;  ///< draws before giving up (a drop inside the ground is redrawn) [1], >= 1
};

/// @brief Rain: drops released at `altitude` uniformly over `area` (or as the mask says).
class RainEmitter final : public Emitter {
 public:
  /// @throws InputError naming the field for a bad area, altitude, velocity, mask or maxTries.
  explicit RainEmitter(RainEmitterParams params);
  Emission emit(const GroundQuery& terrain, std::uint64_t seed, int iteration, int index) const override;

 private:
  RainEmitterParams params_;
  std::vector<double> cdf_;  // cumulative weights of the mask cells (empty: uniform)
};

// ---------------------------------------------------------------------------------------------
/// @brief Parameters of SourceEmitter.
struct SourceEmitterParams {
  Vec3 position{0.0};         ///< the source [m]
  double jitterRadius = 0.0;  ///< emissions are uniform in the ball of this radius around it [m], >= 0
  Vec3 initialVelocity{0.0};  ///< v_0 [m/s], e.g. the direction of the river
  int maxTries = 32;          ///< draws before giving up [1], >= 1
};

/// @brief A river source: a point with a small jitter and an initial velocity.
class SourceEmitter final : public Emitter {
 public:
  /// @throws InputError naming the field for a non-finite value, a negative radius or bad maxTries.
  explicit SourceEmitter(SourceEmitterParams params);
  Emission emit(const GroundQuery& terrain, std::uint64_t seed, int iteration, int index) const override;

 private:
  SourceEmitterParams params_;
};

// ---------------------------------------------------------------------------------------------
/// @brief Parameters of CoastEmitter.
struct CoastEmitterParams {
  std::optional<AreaXY> area;    ///< where to look for water [m]; unset: the terrain's bounds
  double waterLevel = 0.0;       ///< L [m]
  double band = 10.0;            ///< emissions lie closer than this to the shore, horizontally [m], > 0
  double depth = 2.0;            ///< emissions lie between L - depth and L [m], > 0
  double speed = 1.0;            ///< initial speed towards the shore [m/s], >= 0
  std::optional<Vec3> velocity;  ///< if set, the initial velocity of every emission instead [m/s]
  int probeDirections = 16;      ///< horizontal directions probed for the shore [1], >= 4
  int probeSteps = 16;           ///< probes along each direction, band / probeSteps apart [1], >= 1
  int maxTries = 256;            ///< draws before giving up [1], >= 1
};

/// @brief Waves (§5.6.2): particles in the water (below the water level, outside the ground)
/// within `band` of the coast, moving towards it. The shore is found with terrain.inside() only:
/// from the drawn point, probeDirections horizontal rays (at a random rotation) are probed at the
/// point's own height every band / probeSteps; the first ring with ground probes gives the
/// distance to the shore, and the mean direction of those probes approximates -grad(distance to
/// the shore), the initial direction (unless a fixed velocity is given). An emission is
/// therefore always truly within the band; features narrower than the probe spacing may be
/// missed.
class CoastEmitter final : public Emitter {
 public:
  /// @throws InputError naming the field for a bad area, non-finite level, non-positive band or
  /// depth, negative speed, non-finite velocity or bad probe counts.
  explicit CoastEmitter(CoastEmitterParams params);
  Emission emit(const GroundQuery& terrain, std::uint64_t seed, int iteration, int index) const override;

 private:
  CoastEmitterParams params_;
};

// ---------------------------------------------------------------------------------------------
/// @brief Parameters of SurfaceEmitter.
struct SurfaceEmitterParams {
  std::optional<AreaXY> area;  ///< where to draw [m]; unset: the terrain's bounds
  double offset = 0.5;         ///< distance from the surface along its normal [m], > 0
  double normalSpeed = 0.0;    ///< initial speed along the outward normal [m/s]
  Vec3 initialVelocity{0.0};   ///< added initial velocity [m/s]
  int maxTries = 32;           ///< draws before giving up [1], >= 1
};

/// @brief Weathering (§5.7.2): particles just outside the ground. Draws (x, y) in the area,
/// finds the topmost ground by terrain.intersect() from the top of the bounds straight down, and
/// places the particle at hit + normal * offset (redrawn if that is inside the ground or outside
/// the bounds, or if the column holds no ground).
class SurfaceEmitter final : public Emitter {
 public:
  /// @throws InputError naming the field for a bad area, offset, velocity or maxTries.
  explicit SurfaceEmitter(SurfaceEmitterParams params);
  Emission emit(const GroundQuery& terrain, std::uint64_t seed, int iteration, int index) const override;

 private:
  SurfaceEmitterParams params_;
};

// ---------------------------------------------------------------------------------------------
/// @brief Parameters of StrokeEmitter.
struct StrokeEmitterParams {
  std::vector<Vec3> points;   ///< the polyline [m], at least two distinct points
  double jitterRadius = 0.0;  ///< uniform in the ball of this radius around the curve point [m], >= 0
  double tangentSpeed = 0.0;  ///< initial speed along the polyline, in drawing order [m/s]
  Vec3 initialVelocity{0.0};  ///< added initial velocity [m/s]
  int maxTries = 32;          ///< draws before giving up [1], >= 1
};

/// @brief Particles along a 3D polyline (straight segments), uniform in arc length.
class StrokeEmitter final : public Emitter {
 public:
  /// @throws InputError naming the field for too few points, non-finite values, a negative
  /// radius or bad maxTries.
  explicit StrokeEmitter(StrokeEmitterParams params);
  Emission emit(const GroundQuery& terrain, std::uint64_t seed, int iteration, int index) const override;
  /// @brief Length of the polyline [m].
  double length() const { return arc_.back(); }

 private:
  StrokeEmitterParams params_;
  std::vector<double> arc_;  // arc length at each point
};

}  // namespace Atoll::erosion
