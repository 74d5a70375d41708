#pragma once
/// @file EcosystemFiles.h
/// @brief What an ecosystem run produced (EcosystemOutcome), and its files: the one writer of
/// the CLI and Python.
#include <cstdint>
#include <string>
#include <vector>

#include "atoll/ecosystem/Definitions.h"
#include "atoll/ecosystem/Ecosystem.h"
#include "atoll/erosion/Erosion.h"

namespace Atoll::io {

/// @brief The result of running a scene's ecosystem section.
/// @brief One erosion pass between two rounds of a coupled scene (EcosystemSection.h's
/// ErosionCouplingSpec), as it ran.
struct ErosionPassOutcome {
  int afterIteration = 0;         ///< ecosystem iterations run before it
  erosion::ErosionReport report;  ///< its volumes [m^3] (trajectories not kept)
  Grid<float> hardness;           ///< the ground's hardness it eroded (empty: 1 everywhere)
  Grid<float> erosion;            ///< height it removed per sample [m]
  Grid<float> deposition;         ///< height it added per sample [m]
};

struct EcosystemOutcome {
  ecosystem::Definitions definitions;                   ///< what the types and materials are (names, colours)
  ecosystem::Environment environment;                   ///< the environment after the last iteration
  std::vector<ecosystem::EnvironmentalObject> objects;  ///< the objects alive after it
  std::vector<ecosystem::IterationReport> reports;      ///< one per iteration, in order
  std::string sceneJson;                                ///< the resolved section (EcosystemSection.h), as JSON text
  std::vector<ErosionPassOutcome> erosionPasses;        ///< the erosion passes between rounds, in order (coupled scenes)
};

/// @brief The objects of an outcome as JSON: {"time", "water_level", "objects": [{"id", "type",
/// "skeleton", "points", "age", "fitness", "iterations", "forced"}], "iterations": [{"spawned",
/// "died", "alive"}], "erosion_passes": [{"after_iteration", "detached", "deposited"}]}; points [m],
/// age and time [s], volumes [m^3].
std::string ecosystemObjectsJson(const EcosystemOutcome& outcome, int indent = 2);

/// @brief Top view of an outcome: nx*ny*3 RGB bytes, row 0 = north. The final heights
/// hillshaded (sea blue below the water level), every object drawn in its type's display
/// colour: points as discs of their target radius, curves as lines, regions outlined.
std::vector<std::uint8_t> ecosystemPreview(const EcosystemOutcome& outcome);

/// @brief Writes, atomically (all of them or none, StagedFiles), in `dir` (created):
/// <stem>.objects.json (ecosystemObjectsJson), <stem>.ecosystem.exr (channels height [m] and one
/// per material, named after it [amount/m²]), <stem>.currents.exr (channels current_x,
/// current_y [m/s]), <stem>.ecosystem.png (ecosystemPreview) and <stem>.ecosystem.json (the
/// resolved section). Returns the paths written, in that order. Throws InputError for a bad
/// stem, IoError naming the path on failure.
std::vector<std::string> writeEcosystemFiles(const EcosystemOutcome& outcome, const std::string& dir, const std::string& stem);

}  // namespace Atoll::io
