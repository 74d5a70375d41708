#pragma once
/// @file ErosionSection.h
/// @brief The reader of a scene's "erosion" section (docs/erosion.md): the preset it names with
/// the section's overrides merged in, then the run it describes built from the layers below (a
/// terrain in the representation it names, its emitter and its flow fields) as a plain
/// erosion::ErosionSetup. Sees only its section; what it erodes from another section (the
/// island's heights) the pipeline passes in.
#include <cstdint>
#include <new>
#include <optional>
#include <string>

#include "atoll/core/Error.h"
#include "atoll/core/Grid.h"
#include "atoll/core/TriangleMesh.h"
#include "atoll/core/Vec2.h"
#include "atoll/erosion/ErosionRun.h"
#include "atoll/io/JsonFields.h"

namespace Atoll::io {

/// @brief What the section erodes when it is not its own: heights from another section or the
/// caller (voxelised for volumetric representations), a mesh for the "mesh" representation.
struct ErosionLinks {
  const Grid<float>* heights = nullptr;  ///< replaces the preset's initial terrain
  const TriangleMesh* mesh = nullptr;    ///< the terrain of the "mesh" representation
  /// The ground's hardness per sample of the heights (the ecosystem's materials,
  /// ecosystem/ErosionCoupling.h); height_field terrains only.
  const Grid<float>* hardness = nullptr;
  /// Currents [m/s] on a grid seen from the top (the ecosystem's W), added to the section's water
  /// flow, the same at every depth; square cells.
  const Grid<Vec2>* waterCurrents = nullptr;
};

/// @brief The preset merged with the section's overrides (RFC 7386 merge patch; a sub-object
/// whose "kind" changes is replaced), validated. The document's seed is the run's unless the
/// section gives its own. Throws InputError naming the path ("erosion.emitter.area").
json_fields::json resolveErosionSection(const json_fields::json& section, std::optional<std::uint64_t> documentSeed);

/// @brief The section another one must provide to a resolved erosion section: "island" when
/// its terrain starts from the island's heights (terrain.initial = "island"); none otherwise.
std::optional<std::string> erosionInput(const json_fields::json& resolved);

/// @brief Builds the run of a resolved section: parameters, terrain, emitter, flows (Stable
/// Fluids simulated), so that a section it accepts is one the engine can run. Fills `out`'s
/// preset, representation, conservesMatter and sceneJson.
erosion::ErosionSetup buildErosionSetup(const json_fields::json& resolved, const ErosionLinks& links,
                                        erosion::ErosionOutcome& out);

/// @brief Runs f, turning what an erosion section can still throw past its checks into scene
/// errors naming the section: a value nlohmann cannot convert, an allocation that fails despite
/// the memory estimates.
template <class F>
auto guardedErosion(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const json_fields::json::exception& e) {
    throw InputError("erosion", "has a value of the wrong kind: " + json_fields::plainMessage(e.what()));
  } catch (const std::bad_alloc&) {
    throw InputError("erosion", "ran out of memory building or running the terrain; use fewer cells, voxels or particles");
  }
}

}  // namespace Atoll::io
