#pragma once
/// @file ErosionRun.h
/// @brief A whole erosion run, once its terrain, emitter and flows are built: particles are
/// traced and the terrain changed (Erosion.h), flows rebuilt between iterations where asked, and
/// the results returned as plain grids and a mesh. No JSON, no files: io/scene/ErosionSection.h
/// builds an ErosionSetup from a scene's "erosion" section, pipeline/ runs it.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "atoll/core/Grid.h"
#include "atoll/core/Grid3.h"
#include "atoll/core/Progress.h"
#include "atoll/core/TriangleMesh.h"
#include "atoll/erosion/Emitter.h"
#include "atoll/erosion/Erosion.h"
#include "atoll/terrain/ErodibleTerrain.h"

namespace Atoll::erosion {

/// @brief What an erosion run produced. Height-based runs fill the 2D grids, volumetric ones
/// (density or binary voxels, implicit) the 3D grids; every run fills `mesh`.
struct ErosionOutcome {
  std::string preset;           ///< preset name
  std::string representation;   ///< height_field, layered, density_voxels, binary_voxels, implicit, mesh
  bool conservesMatter = true;  ///< false for presets that simulate corrosion on purpose
  ErosionReport report;
  std::optional<Grid<float>> height;            ///< final heights [m]
  std::optional<Grid<float>> erosion;           ///< height removed per sample [m]
  std::optional<Grid<float>> deposition;        ///< height added per sample [m]
  std::optional<Grid3<float>> density;          ///< final density per voxel [0, 1]
  std::optional<Grid3<float>> voxelErosion;     ///< density removed per voxel [0, 1]
  std::optional<Grid3<float>> voxelDeposition;  ///< density added per voxel [0, 1]
  /// @brief The material per voxel, as its hardness (1 = reference rock, larger = harder), when
  /// the voxel terrain has one (karst's limestone and soft layer, the wind's rock columns).
  std::optional<Grid3<float>> voxelMaterial;
  TriangleMesh mesh;  ///< the final ground surface (height field grid, iso-surface of the density, or the eroded mesh)
  std::vector<float> vertexErosion;     ///< mesh representation: how far each vertex moved in [m]
  std::vector<float> vertexDeposition;  ///< mesh representation: how far each vertex moved out [m]
  std::string sceneJson;                ///< the resolved erosion section: preset with overrides applied
  int flowRefreshes = 0;                ///< flow fields rebuilt during the run ("refresh_every")
};

/// @brief The flow of one medium (air or water) through a run.
struct MediumFlow {
  std::unique_ptr<FlowField> flow;  ///< null: the medium is still
  int refreshEvery = 0;             ///< rebuild the flow every k iterations (0: never)
  /// @brief Builds the flow again from the terrain as it is now (called when refreshEvery is due).
  std::function<std::unique_ptr<FlowField>()> rebuild;
};

/// @brief Everything a run needs, built (io/scene/ErosionSection.h does it from a scene).
struct ErosionSetup {
  ErosionParams params;
  std::unique_ptr<terrain::ErodibleTerrain> ground;  ///< declared first: the flows' rebuilders refer to it
  Grid3Geometry voxels;                              ///< sampling of volumetric results (implicit terrains)
  std::unique_ptr<Emitter> emitter;
  MediumFlow air, water;
};

/// @brief Runs the particles of `setup` on its terrain and fills `out`'s report, results and
/// mesh (`out`'s names and resolved section are the caller's). Throws Cancelled if the job is
/// cancelled (the terrain is then part-changed; the caller discards it).
void runErosion(ErosionSetup& setup, ErosionOutcome& out, JobControl* job = nullptr);

}  // namespace Atoll::erosion
