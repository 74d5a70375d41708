#pragma once
/// @file EcosystemRun.h
/// @brief Runs a scene's "ecosystem" section (thesis ch. 3): its terrain resolved (the island's
/// heights, the erosion's, or a synthetic one), the ecosystem built (io/scene/EcosystemSection.h)
/// and iterated. What it takes from another section is resolved here, never inside an engine.
#include <string>

#include "atoll/core/Grid.h"
#include "atoll/core/Progress.h"
#include "atoll/erosion/ErosionRun.h"
#include "atoll/io/EcosystemFiles.h"
#include "atoll/io/scene/Document.h"
#include "atoll/island/IslandGenerator.h"

namespace Atoll::pipeline {

/// @brief What the ecosystem section may take from the sections run before it.
struct EcosystemLinks {
  const Grid<float>* heights = nullptr;              ///< given heights: replace the section's terrain
  const island::IslandFields* island = nullptr;      ///< the island already generated, if any
  const erosion::ErosionOutcome* erosion = nullptr;  ///< the erosion already run, if any
  const Grid<double>* mask = nullptr;  ///< the fitness mask λ(p) in [0, 1] on the terrain's samples (painted by the artist)
};

/// @brief Runs the ecosystem section of `document`: the terrain is `links.heights` when given,
/// otherwise what the section's terrain.initial names (the island's heights, the erosion's final
/// heights, generated or run here when `links` does not hold them, or a synthetic terrain); the
/// water level is the section's, else the island's (island terrain) or the erosion's (eroded
/// terrain), else 0.
/// Progress goes from 0 to 1 over the iterations through `job`, which may cancel between two
/// iterations (Cancelled). Throws InputError naming the JSON path.
io::EcosystemOutcome runEcosystem(const io::SceneDocument& document, const EcosystemLinks& links = {}, JobControl* job = nullptr);

/// @brief As runEcosystem, on scene JSON text (docs/scene-file.md).
io::EcosystemOutcome runEcosystemScene(const std::string& sceneJson, const Grid<float>* givenHeights = nullptr,
                                       JobControl* job = nullptr, const Grid<double>* mask = nullptr);

/// @brief Checks the ecosystem section of `document` without generating, eroding or iterating
/// anything: its definitions compiled, its terrain, objects and events read, and the sections it
/// takes its terrain from present. Returns the line `atoll validate` prints
/// ("ecosystem (12 object types, 7 materials, cone terrain 128x128, 10 iterations)").
std::string checkEcosystem(const io::SceneDocument& document);

}  // namespace Atoll::pipeline
