#pragma once
/// @file SceneRun.h
/// @brief The only place where engines meet: a scene document's sections run in order
/// (io::sceneSections()), and what one section takes from another is resolved here, never
/// inside an engine (the erosion of an island erodes the heights the island section gave, the
/// ecosystem grows on the island's or the eroded heights).
#include <optional>
#include <string>
#include <vector>

#include "atoll/core/Grid.h"
#include "atoll/core/Progress.h"
#include "atoll/core/TriangleMesh.h"
#include "atoll/core/Vec2.h"
#include "atoll/erosion/ErosionRun.h"
#include "atoll/io/EcosystemFiles.h"
#include "atoll/io/scene/Document.h"
#include "atoll/island/IslandGenerator.h"

namespace Atoll::pipeline {

/// @brief What a scene's sections produced; a section absent from the scene leaves its field empty.
struct SceneResults {
  std::optional<island::IslandFields> island;
  std::optional<erosion::ErosionOutcome> erosion;
  std::optional<io::EcosystemOutcome> ecosystem;
  std::vector<std::string> ran;  ///< the sections run, in order
};

/// @brief Runs every section of the document in order: the island, then its erosion (on the
/// island's heights when the erosion section's terrain starts from "island"), then the
/// ecosystem (pipeline/EcosystemRun.h: on the island's or the eroded heights when its terrain
/// starts from "island" or "eroded"). `job` reports
/// progress over the whole scene and may cancel it. Throws InputError naming the JSON path.
SceneResults runScene(const io::SceneDocument& document, JobControl* job = nullptr);

/// @brief Checks every section of the document without running a particle or writing a file;
/// returns one line per section ("island: grid 512x512, cell 7.42 m").
std::vector<std::string> checkScene(const io::SceneDocument& document);

/// @brief Runs the "erosion" section of a scene (JSON text; docs/erosion.md). `givenHeight`,
/// if set, replaces its initial terrain (voxelised for volumetric representations); otherwise a
/// terrain starting from "island" erodes the scene's island section. `givenMesh`, if set, is
/// the terrain of the "mesh" representation (which otherwise reads terrain.mesh, a PLY file, or
/// builds the solid under the initial heights). Throws InputError naming the bad field,
/// Cancelled if the job is cancelled.
erosion::ErosionOutcome runErosionScene(const std::string& sceneJson, const Grid<float>* givenHeight = nullptr,
                                        JobControl* job = nullptr, const TriangleMesh* givenMesh = nullptr);

/// @brief Runs the "erosion" section of `document` on `heights` [m] (an ecosystem's terrain between
/// two rounds, pipeline/EcosystemRun.h), with the ground's `hardness` per sample of `heights` and
/// the `waterCurrents` [m/s] seen from the top added to its water flow (either may be null).
/// Throws InputError naming the field (a hardness needs a height_field terrain), Cancelled.
erosion::ErosionOutcome runCoupledErosion(const io::SceneDocument& document, const Grid<float>& heights,
                                          const Grid<float>* hardness, const Grid<Vec2>* waterCurrents,
                                          JobControl* job = nullptr);

/// @brief Builds everything a run of the scene's erosion section needs without running a
/// particle (the island generated, Stable Fluids simulated); returns the preset,
/// representation and resolved section; throws like runErosionScene.
erosion::ErosionOutcome checkErosionScene(const std::string& sceneJson);

/// @brief The preset merged with the overrides of a scene's erosion section, as JSON text,
/// validated (for the CLI's and the add-on's "show resolved parameters").
std::string resolveErosionScene(const std::string& sceneJson);

}  // namespace Atoll::pipeline
