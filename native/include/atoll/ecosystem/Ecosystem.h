#pragma once
/// @file Ecosystem.h
/// @brief The loop of semantic terrain generation (thesis §3.3.1): environmental objects appear
/// where they fit best, shape their skeleton to the environment, change it (heights, materials,
/// currents), and die when it no longer suits them.
///
/// One iteration:
///  0. the geomorphic events (Events.h) are applied at `time` to the initial water level L0,
///     terrain H0 and user currents W*_user the artist gave: they make the environment's water
///     level, base heights, user currents and surface temperature (and, when these changed, its
///     heights and currents are recomputed from them before anything is sampled);
///  1. the environment's variables (Variables.h) are sampled on the grid;
///  2. each object already there is re-evaluated: its fitness ω at its skeleton (the mean over
///     the skeleton's points) with its age; below its type's survival threshold it dies (an
///     object the artist forced never dies); the others refit their skeleton to Γ, with fewer
///     fitting steps the longer they have been stable (§3.4.2);
///  3. each type spawns up to `spawnsPerType` objects: the seed is the grid sample of highest
///     ω × mask (ties: the first sample in row order) away from the type's own objects, the
///     skeleton is fitted from it (points: gradient ascent on Γ; curves: a snake seeded along
///     Γ's contour; regions: a circle of the target area), and the object is kept when ω at its
///     fitted skeleton reaches the survival threshold and the skeleton keeps away from the type's
///     objects; otherwise the samples around that seed are set aside and the next best is tried
///     (at most 4 × spawnsPerType + 4 seeds per type and iteration);
///  4. the environment is updated from the objects: heights (eq. 3.9), currents (W_user +
///     W_simulation + W_objects, §3.5.3), and every material run to its steady state (eq. 3.7)
///     with the objects' deposition and absorption around their skeletons (§3.5.1), weighted by
///     their growth γ(age);
///  5. time and ages advance by `iterationTime`; the environment keeps the events as they were at
///     the start of the iteration until the next one applies them at the new time.
/// Deterministic: the same definitions, terrain, settings and seed give the same objects and
/// fields bit for bit, whatever the thread count.
///
/// Work saved without changing a bit: a type's distance, direction and inside fields are computed
/// only when an expression reads them (the spacing of new objects from their type's objects uses
/// markNear(), which visits only the samples around each object), an iteration starts from the
/// fields the last one ended with (unless the artist added, removed or reshaped an object since),
/// and after a type's objects change only the ω and Γ that read its fields are evaluated again.
#include <cstdint>
#include <vector>

#include "atoll/core/Grid.h"
#include "atoll/core/Progress.h"
#include "atoll/ecosystem/Definitions.h"
#include "atoll/ecosystem/Events.h"
#include "atoll/ecosystem/MaterialTransport.h"
#include "atoll/ecosystem/Skeleton.h"
#include "atoll/ecosystem/SkeletonFields.h"
#include "atoll/ecosystem/SkeletonFitting.h"
#include "atoll/flow/TerrainWind.h"

namespace Atoll::ecosystem {

/// @brief The environment E = (H, W, L, M) of §3.3.1, on one 2D grid in world units.
/// The events (Events.h) are in it: baseHeights, waterLevel, userCurrents and temperature are the
/// artist's values with the events applied at the start of the last iteration.
struct Environment {
  Grid<float> baseHeights;              ///< H0: the terrain given, with subsidence and uplift [m]
  Grid<float> heights;                  ///< H: H0 with the objects' height modifiers (eq. 3.9) [m]
  double waterLevel = 0.0;              ///< L: L0 with the water-level events [m]
  double temperature = 0.0;             ///< T0: the water's surface temperature with the temperature events [°C]
  Grid<Vec2> userCurrents;              ///< W_user [m/s]: current strokes and the storms blowing; empty: none
  Grid<Vec2> currents;                  ///< W = W_user + W_simulation + W_objects [m/s]
  std::vector<Grid<double>> materials;  ///< M, one field per material of the definitions [amount/m^2]
  double time = 0.0;                    ///< simulated time [s]
};

/// @brief One environmental object of the scene.
struct EnvironmentalObject {
  std::uint64_t id = 0;  ///< unique in its ecosystem, in order of appearance
  int type = 0;          ///< index into the definitions' types
  Skeleton skeleton;     ///< in world XY [m]
  double age = 0.0;      ///< time since it appeared [s]
  double fitness = 0.0;  ///< ω at its skeleton at its last evaluation
  int iterations = 0;    ///< iterations it has lived through
  bool forced = false;   ///< placed by the artist: kept whatever its fitness
};

/// @brief How the loop runs.
struct EcosystemSettings {
  double iterationTime = 1.0;    ///< time one iteration stands for [s]: ages, γ(t), `time`
  int spawnsPerType = 1;         ///< most new objects of each type per iteration
  FitSettings fitting;           ///< skeleton fitting of a new object (SkeletonFitting.h)
  int stableFittingSteps = 10;   ///< fewest fitting steps of an old object (its steps shrink as 1/(1 + iterations))
  TransportSettings transport;   ///< the materials' steady state (MaterialTransport.h)
  bool simulateCurrents = true;  ///< W_simulation from the terrain (TerrainWind.h); false: none
  flow::TerrainWindParams currentSimulation{{0.5, 0.0}, 0.0};  ///< its prevailing current a [m/s] and Venturi k_w [1/m]
  Grid<double> mask;                    ///< λ(p) in [0, 1] multiplying every fitness for spawning; empty: 1
  std::vector<GeomorphicEvent> events;  ///< scheduled geomorphic events (Events.h), applied at every iteration
  double surfaceTemperature = 26.0;     ///< T0, the water's temperature at its surface [°C]
  double temperatureLapse = 0.02;       ///< c: how much colder the water is per metre of depth [°C/m]
  double startTime = 0.0;               ///< the environment's time before the first iteration [s], >= 0
                                        ///< (an ecosystem continued from an earlier run starts where it ended)
};

/// @brief What one iteration did.
struct IterationReport {
  int spawned = 0;                         ///< objects that appeared
  int died = 0;                            ///< objects removed
  int alive = 0;                           ///< objects after the iteration
  std::vector<TransportReport> materials;  ///< each material's steady-state run
};

/// @brief An ecosystem: definitions, environment, objects; iterated by the artist.
class Ecosystem {
 public:
  /// @param definitions compiled definitions (compileDefinitions()).
  /// @param heights the terrain H0 [m] (at least 2 x 2 finite samples); the environment's grid.
  /// @param waterLevel L0 [m], the water level before any event.
  /// @throws InputError naming the field for a bad grid, water level, settings, mask or event
  /// ("events[k].<field>").
  Ecosystem(CompiledDefinitions definitions, Grid<float> heights, double waterLevel, EcosystemSettings settings = {});

  /// @brief Runs one iteration (see the file comment). Progress and cancellation through `job`;
  /// a cancelled iteration leaves the ecosystem as it was.
  IterationReport iterate(JobControl* job = nullptr);

  /// @brief Places an object of `type` with `skeleton` (the artist forcing it), kept whatever its
  /// fitness; the environment is updated at the next iteration. Returns its id.
  /// @throws InputError for an unknown type or a skeleton of the wrong kind or shape.
  /// `age` [s], finite and >= 0: how long it has lived already (an object carried over from an
  /// earlier run keeps its growth γ(age)).
  std::uint64_t addObject(int type, Skeleton skeleton, bool forced = true, double age = 0.0);
  /// @brief Removes object `id`; false when there is none.
  bool removeObject(std::uint64_t id);
  /// @brief Replaces the skeleton of object `id` (moved or reshaped by the artist); false when
  /// there is none. @throws InputError for a skeleton of the wrong kind or shape.
  bool reshapeObject(std::uint64_t id, Skeleton skeleton);
  /// @brief Sets the initial water level L0 [m], the one the water-level events start from (the
  /// level is L0 + Σ ΔL_e t_e); the objects feel it at the next iteration.
  /// @throws InputError "water_level" when not finite.
  void setWaterLevel(double waterLevel);
  /// @brief Sets the user's currents W*_user [m/s] on the environment's grid (empty: none), to
  /// which the storms add theirs; the objects feel them at the next iteration.
  void setUserCurrents(Grid<Vec2> currents);
  /// @brief Replaces the terrain H0 [m] (the same grid: an erosion pass between iterations
  /// changed it); the objects stay, the events apply to it, and the environment is recomputed at
  /// the next iteration. @throws InputError "heights" for another grid or non-finite samples.
  void setTerrain(Grid<float> heights);
  /// @brief A steady supply of material `material` [amount/(m^2 s)] on the environment's grid,
  /// added to the objects' deposition at every steady state (eq. 3.7's source term): the sediment
  /// an erosion pass deposited feeds the sand it lies as (ErosionCoupling.h). Empty: none. Felt
  /// from the next iteration on. @throws InputError "ground_sources" for an unknown material,
  /// another grid, or negative or non-finite values.
  void setGroundSource(int material, Grid<double> rate);
  /// @brief Schedules a geomorphic event (Events.h), applied from the next iteration on (the
  /// artist adding one between iterations); settings().events lists it.
  /// @throws InputError naming "events[k].<field>", k its index, for a bad event.
  void addEvent(GeomorphicEvent event);

  /// @brief The water level L0 before the events [m] (the one given or set).
  double initialWaterLevel() const { return initialWaterLevel_; }
  /// @brief The terrain H0 before subsidence and uplift [m].
  const Grid<float>& initialHeights() const { return initialHeights_; }

  /// @brief ω of type `type` at every sample of the environment as it is now, for an age of 0.
  Grid<double> fitnessMap(int type) const;

  const Environment& environment() const { return env_; }
  const std::vector<EnvironmentalObject>& objects() const { return objects_; }
  const CompiledDefinitions& definitions() const { return defs_; }
  const EcosystemSettings& settings() const { return settings_; }

 private:
  IterationReport iterateOn(JobControl* job);
  bool applyEventsNow();
  void updateEnvironment(IterationReport& report);
  void updateHeightsAndCurrents();
  void updateMaterials(IterationReport& report);
  CompiledDefinitions defs_;
  EcosystemSettings settings_;
  double initialWaterLevel_ = 0.0;           // L0 [m]
  Grid<float> initialHeights_;               // H0 before the events [m]
  Grid<Vec2> initialUserCurrents_;           // W*_user [m/s]; empty: none
  std::vector<Grid<double>> groundSources_;  // per material: a steady supply [amount/(m^2 s)]; empty: none
  // W_simulation and the heights and water level it was computed from (recomputed when they change).
  Grid<Vec2> simulatedCurrents_;
  Grid<float> simulatedHeights_;
  double simulatedLevel_ = 0.0;
  Environment env_;
  std::vector<EnvironmentalObject> objects_;
  // The skeleton fields of each type for objects_ as the last iteration left them (empty when the
  // artist added, removed or reshaped an object since): the next iteration starts from them.
  std::vector<SkeletonField> fields_;
  // Per type: 1 when an expression reads its distance, direction or inside field (only those
  // fields are computed; the others stay empty).
  std::vector<char> fieldRead_;
  // fitnessReads_[u * types + t], fittingReads_[u * types + t]: 1 when ω, Γ of type u read a
  // field of type t (they change when type t's objects do).
  std::vector<char> fitnessReads_, fittingReads_;
  std::uint64_t nextId_ = 1;
};

}  // namespace Atoll::ecosystem
