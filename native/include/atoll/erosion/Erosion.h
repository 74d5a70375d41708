#pragma once
/// @file Erosion.h
/// @brief Particle erosion (thesis §5.4-5.5) on any ErodibleTerrain: particles fall, drift with
/// the medium, hit the ground, detach and deposit matter, and the terrain changes.
#include <cstdint>
#include <functional>
#include <vector>

#include "atoll/core/Progress.h"
#include "atoll/core/Vec3.h"
#include "atoll/erosion/Emitter.h"
#include "atoll/erosion/ErosionParams.h"
#include "atoll/flow/FlowField.h"
#include "atoll/terrain/ErodibleTerrain.h"

namespace Atoll::erosion {

using flow::FlowField;  // the flow layer (flow/) owns velocity fields; erosion is carried by them

/// @brief The mass balance and statistics of a run. Volumes in m^3.
struct ErosionReport {
  double detached = 0.0;                        ///< total volume the terrain gave to particles
  double deposited = 0.0;                       ///< total volume particles laid down on the terrain
  double emitted = 0.0;                         ///< sediment the particles carried at emission (initial_load)
  double suspended = 0.0;                       ///< still carried at the end: by particles past their lifetime, adrift, dissolved
                                                ///< (depositOnSettle false), or that found no room to deposit
  double lost = 0.0;                            ///< carried out of the terrain's bounds
  double notApplied = 0.0;                      ///< asked of the terrain and not given: detachments that found less matter
                                                ///< (other particles took it first) plus deposits that found no room
  double volumeBefore = 0.0;                    ///< terrain matter volume before the run
  double volumeAfter = 0.0;                     ///< terrain matter volume after the run
  std::uint64_t particles = 0;                  ///< particles emitted
  std::uint64_t steps = 0;                      ///< integration steps of all particles
  std::uint64_t contacts = 0;                   ///< ground contacts
  std::uint64_t skippedEmissions = 0;           ///< emissions the emitter could not place
  std::vector<std::vector<Vec3>> trajectories;  ///< recorded particle paths (ErosionParams::recordTrajectories)

  /// @brief Sediment bookkeeping of the particles: detached + emitted - deposited - suspended - lost
  /// (0 up to rounding: particles carry only what the terrain gave them).
  double particleBalance() const { return detached + emitted - deposited - suspended - lost; }
  /// @brief Terrain bookkeeping: (after - before) - (deposited - detached) (0 up to rounding when
  /// the representation conserves matter).
  double terrainBalance() const { return (volumeAfter - volumeBefore) - (deposited - detached); }
};

/// @brief Runs `params.iterations` iterations of `params.particlesPerIteration` particles.
/// Within an iteration particles are traced in parallel against the terrain as it was at the
/// start of the iteration; their changes are then applied in particle order. The result is
/// therefore the same whatever the thread count. `airFlow` / `waterFlow` may be null (still air
/// or water). Throws InputError on bad parameters, Cancelled if `job` is cancelled.
/// `beforeIteration(i)`, if set, runs before iteration i (on the calling thread, nothing else
/// running): where flow fields that depend on the terrain are refreshed.
ErosionReport erode(terrain::ErodibleTerrain& terrain, const ErosionParams& params, const Emitter& emitter,
                    const FlowField* airFlow = nullptr, const FlowField* waterFlow = nullptr, JobControl* job = nullptr,
                    const std::function<void(int iteration)>& beforeIteration = {});

/// @brief Checks every parameter; throws InputError naming the first bad one.
void validateErosionParams(const ErosionParams& params);

}  // namespace Atoll::erosion
