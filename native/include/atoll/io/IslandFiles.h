#pragma once
/// @file IslandFiles.h
/// @brief Writes a generated island as files: EXR fields, PNG preview, PLY mesh.
#include <string>

#include "atoll/island/IslandGenerator.h"

namespace Atoll::io {

/// @brief Paths of the files written for one island.
struct IslandFilePaths {
  std::string exr;    ///< channels height, coral, xtilde (FLOAT) and region (UINT)
  std::string png;    ///< shaded top-view preview, north up
  std::string ply;    ///< quad mesh with per-vertex height, coral, xtilde and region
  std::string scene;  ///< the scene JSON that produced them (empty if not written)
};

/// @brief Writes <dir>/<stem>.exr, .png and .ply (creating dir), and <stem>.scene.json when
/// `sceneJson` is given, atomically: all of them or none (StagedFiles). Throws IoError on failure.
IslandFilePaths writeIslandFiles(const island::IslandFields& island, const std::string& dir, const std::string& stem,
                                 const std::string* sceneJson = nullptr);

}  // namespace Atoll::io
