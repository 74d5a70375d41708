#pragma once
/// @file ErosionFiles.h
/// @brief Writes the outcome of an erosion run as files: the one writer of the CLI and Python.
#include <string>
#include <vector>

#include "atoll/erosion/ErosionRun.h"

namespace Atoll::io {

/// @brief Writes, atomically (all of them or none, StagedFiles), in `dir` (created):
/// height-based results <stem>.exr (channels height, erosion, deposition [m]); volumetric ones
/// <stem>.vdb (grids density, erosion, deposition, and material where the terrain has one); every
/// result <stem>.ply (the surface; the mesh representation with per-vertex erosion and deposition
/// [m]) and <stem>.erosion.json (the resolved section). Returns the paths written, in that order.
/// Throws IoError naming the path on failure.
std::vector<std::string> writeErosionFiles(const erosion::ErosionOutcome& outcome, const std::string& dir,
                                           const std::string& stem);

}  // namespace Atoll::io
