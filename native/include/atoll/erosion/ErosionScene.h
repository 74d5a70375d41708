#pragma once
/// @file ErosionScene.h
/// @brief A whole erosion run from a scene file's "erosion" section: a preset (data) with the
/// caller's overrides, its terrain (synthetic, the scene's island, or a given height field) in
/// the representation it names, its emitter and flow fields; and the results as plain grids.
#include <optional>
#include <string>
#include <vector>

#include "atoll/core/Grid.h"
#include "atoll/core/Grid3.h"
#include "atoll/core/Progress.h"
#include "atoll/erosion/Erosion.h"
#include "atoll/mesh/HeightFieldMesh.h"

namespace Atoll::erosion {

/// @brief What an erosion run produced. Height-based runs fill the 2D grids, volumetric ones
/// (density or binary voxels, implicit) the 3D grids; every run fills `mesh`.
struct ErosionOutcome {
  std::string preset;          ///< preset name
  std::string representation;  ///< height_field, layered, density_voxels, binary_voxels, implicit, mesh
  bool conservesMatter = true; ///< false for presets that simulate corrosion on purpose
  ErosionReport report;
  std::optional<Grid<float>> height;        ///< final heights [m]
  std::optional<Grid<float>> erosion;       ///< height removed per sample [m]
  std::optional<Grid<float>> deposition;    ///< height added per sample [m]
  std::optional<Grid3<float>> density;      ///< final density per voxel [0, 1]
  std::optional<Grid3<float>> voxelErosion;     ///< density removed per voxel [0, 1]
  std::optional<Grid3<float>> voxelDeposition;  ///< density added per voxel [0, 1]
  /// @brief The material per voxel, as its hardness (1 = reference rock, larger = harder), when
  /// the voxel terrain has one (karst's limestone and soft layer, the wind's rock columns).
  std::optional<Grid3<float>> voxelMaterial;
  mesh::TriangleMesh mesh;  ///< the final ground surface (height field grid, iso-surface of the density, or the eroded mesh)
  std::vector<float> vertexErosion;     ///< mesh representation: how far each vertex moved in [m]
  std::vector<float> vertexDeposition;  ///< mesh representation: how far each vertex moved out [m]
  std::string sceneJson;    ///< the resolved erosion section: preset with overrides applied
  int flowRefreshes = 0;    ///< flow fields rebuilt during the run ("refresh_every")
};

/// @brief Runs the "erosion" section of a scene (JSON text; docs/erosion.md). `givenHeight`,
/// if set, replaces the preset's initial terrain (voxelised for volumetric representations).
/// `givenMesh`, if set, is the terrain of the "mesh" representation (which otherwise reads
/// terrain.mesh, a PLY file, or builds the solid under the initial heights).
/// Throws InputError naming the bad field, Cancelled if the job is cancelled.
ErosionOutcome runErosionScene(const std::string& sceneJson, const Grid<float>* givenHeight = nullptr,
                               JobControl* job = nullptr, const mesh::TriangleMesh* givenMesh = nullptr);

/// @brief Checks everything a run of the scene's erosion section needs without running a
/// particle: the parameters, the terrain, the emitter and the flows are built (Stable Fluids
/// simulated, an island generated), so a scene it accepts is one the engine can run. Returns
/// the preset, representation and resolved scene; throws like runErosionScene.
ErosionOutcome checkErosionScene(const std::string& sceneJson);

/// @brief The preset merged with the overrides of a scene's erosion section, as JSON text,
/// validated (for the CLI's and the add-on's "show resolved parameters").
std::string resolveErosionScene(const std::string& sceneJson);

}  // namespace Atoll::erosion
