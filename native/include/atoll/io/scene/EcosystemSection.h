#pragma once
/// @file EcosystemSection.h
/// @brief The reader and writer of a scene's "ecosystem" section (docs/scene-file.md): the
/// definitions it names (the built-in library, an inline document or a file), the terrain it
/// grows on (another section's heights or a synthetic one), the loop's settings, the artist's
/// current strokes, forced objects and geomorphic events, read into a plain EcosystemSpec; then
/// the ecosystem::Ecosystem it describes. Sees only its section: the island's or the erosion's
/// heights, when the terrain starts from them, the pipeline passes in.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "atoll/core/Grid.h"
#include "atoll/core/Vec2.h"
#include "atoll/ecosystem/Definitions.h"
#include "atoll/ecosystem/Ecosystem.h"
#include "atoll/io/JsonFields.h"

namespace Atoll::io {

/// @brief The most iterations one ecosystem section may run.
inline constexpr int kMaxEcosystemIterations = 10000;
/// @brief The most fitting iterations of a new object, and the most Euler steps of one
/// material's steady state.
inline constexpr int kMaxEcosystemFitIterations = 100000;
inline constexpr int kMaxEcosystemTransportSteps = 10000000;
/// @brief The most forced objects and events of one section.
inline constexpr std::size_t kMaxEcosystemObjects = 100000;
inline constexpr std::size_t kMaxEcosystemEvents = 10000;

/// @brief Where the ecosystem's terrain H0 comes from.
enum class EcosystemTerrainSource {
  Island,  ///< the island section's heights
  Eroded,  ///< the erosion section's final heights (a height-based erosion)
  Cone,    ///< a round island: a cone of `height` and base `radius` on a floor at `floor`
  Canyon,  ///< a V-shaped valley along X: `floor` on its axis y = 0, `height` from |y| = width / 2
  Flat,    ///< flat ground at `height`
};

/// @brief The name a scene file gives the source ("island", "eroded", "cone", "canyon", "flat").
const char* terrainSourceName(EcosystemTerrainSource source);

/// @brief The terrain of the section. Synthetic terrains are centred on the origin: sample
/// (i, j) lies at ((i - (nx - 1) / 2) cellSize, (j - (ny - 1) / 2) cellSize).
struct EcosystemTerrainSpec {
  EcosystemTerrainSource source = EcosystemTerrainSource::Cone;
  int nx = 128, ny = 128;  ///< samples along X and Y (synthetic terrains)
  double cellSize = 2.0;   ///< spacing of the samples [m] (synthetic terrains)
  double height = 10.0;    ///< Cone: summit; Canyon: rims; Flat: the ground [m]
  double floor = -30.0;    ///< Cone: the sea floor around it; Canyon: the valley's bottom [m]
  double radius = 100.0;   ///< Cone: base radius, where it meets the floor [m]
  double width = 100.0;    ///< Canyon: rim-to-rim width [m]
};

/// @brief A current stroke of the artist, seen from the top (W_user, §3.5.3).
struct CurrentStrokeSpec {
  std::vector<Vec2> points;  ///< in drawing order [m]
  double speed = 1.0;        ///< on the stroke [m/s]
  double sigma = 10.0;       ///< width of its Gaussian falloff [m]
};

/// @brief An object the artist places before the first iteration.
struct ForcedObjectSpec {
  std::string type;              ///< the name of an object type of the definitions
  int typeIndex = -1;            ///< its index in the definitions
  ecosystem::Skeleton skeleton;  ///< of the type's kind [m]
  bool forced = true;            ///< kept whatever its fitness
  double age = 0.0;              ///< how long it has lived already [s] (an object carried over from an earlier run)
};

/// @brief How the scene alternates ecosystem iterations and erosion passes on an eroded terrain
/// (the section's "erosion" key; pipeline/EcosystemRun.h, ecosystem/ErosionCoupling.h): the
/// erosion section runs first, as always; then `rounds` times the ecosystem runs its iterations,
/// and between two rounds the erosion section runs again on the ecosystem's terrain, with the
/// ground's hardness from the materials and the ecosystem's currents in its water. What each
/// erosion pass deposits feeds the sediment material from the next round on.
struct ErosionCouplingSpec {
  int rounds = 1;                ///< ecosystem runs of `iterations` each, an erosion pass between two
  bool hardness = true;          ///< the materials' hardness factors make the erosion's hardness
  bool currents = true;          ///< the currents W are added to the erosion's water flow
  double cover = 1.0;            ///< M_half [amount/m^2]: the amount of a material covering half the ground
  std::string sedimentMaterial;  ///< the material the deposited sediment supplies; empty: none
  int sedimentIndex = -1;        ///< its index in the definitions
  double sedimentRate = 0.1;     ///< r [amount/(m^3 s)]: supply per metre of deposit
};

/// @brief Everything an ecosystem section says, checked.
struct EcosystemSpec {
  std::string definitionsSource = "default";   ///< "default", "inline", or the path of the file read
  ecosystem::CompiledDefinitions definitions;  ///< compiled with `seed`
  EcosystemTerrainSpec terrain;
  std::optional<double> waterLevel;  ///< L [m]; absent: the island's (or 0)
  int iterations = 10;
  ecosystem::EcosystemSettings settings;   ///< iteration time, spawns, fitting, transport, currents, events, temperature
  std::vector<CurrentStrokeSpec> strokes;  ///< W_user
  std::vector<ForcedObjectSpec> objects;
  std::optional<ErosionCouplingSpec> erosion;  ///< alternating with erosion passes; absent: the ecosystem alone
  std::uint64_t seed = 0;
};

/// @brief Reads the "ecosystem" section. The document's seed is the section's unless it gives
/// its own. Throws InputError naming the JSON path of the first bad value
/// ("ecosystem.events[1].sigma", "ecosystem.definitions.types.reef.fitness: column 7: ..."),
/// unknown keys included (with the known ones); IoError naming "ecosystem.definitions" when a
/// definitions file cannot be read. A relative definitions path is read from the working
/// directory, like the erosion section's terrain.mesh.
EcosystemSpec readEcosystemSection(const json_fields::json& section, std::optional<std::uint64_t> documentSeed = std::nullopt);

/// @brief The section as it ran: every key written, the definitions inline, the water level the
/// run used. Read back, it gives the same spec.
json_fields::json ecosystemSectionJson(const EcosystemSpec& spec, double waterLevel);

/// @brief The section another one must provide: "island" for the island's heights, "erosion"
/// for the eroded ones; none for a synthetic terrain.
std::optional<std::string> ecosystemInput(const EcosystemSpec& spec);

/// @brief The heights of a synthetic terrain (Cone, Canyon, Flat) [m].
/// @throws InputError("ecosystem.terrain.initial") for Island and Eroded.
Grid<float> syntheticTerrain(const EcosystemTerrainSpec& terrain);

/// @brief The artist's current strokes (flow/StrokeFlow.h, eq. 2.3 seen from the top) sampled on
/// `geometry` [m/s]; empty when there are none. Errors name "ecosystem.currents.strokes[k]".
Grid<Vec2> userCurrents(const std::vector<CurrentStrokeSpec>& strokes, const GridGeometry& geometry);

/// @brief The ecosystem the spec describes on `heights` [m] at water level L [m], with the user
/// currents sampled and the forced objects placed (not iterated yet). Errors name the JSON path.
ecosystem::Ecosystem buildEcosystem(const EcosystemSpec& spec, Grid<float> heights, double waterLevel);

/// @brief A scene to run when the CLI is given none: the default island (at 128 x 128 samples)
/// with an ecosystem section on its heights using the built-in definitions, as JSON text.
std::string defaultEcosystemSceneJson();

}  // namespace Atoll::io
