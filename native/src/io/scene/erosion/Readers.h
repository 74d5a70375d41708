#pragma once
/// @file Readers.h
/// @brief The parts of the erosion section's reader (io/scene/ErosionSection.h), private to it:
/// what the run is built on (Built), the field readers they share, and each part's entry point:
/// the terrain (Terrain.cpp), the emitter (Emitters.cpp), the flows (Flows.cpp).
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "atoll/core/Error.h"
#include "atoll/core/Grid.h"
#include "atoll/core/Grid3.h"
#include "atoll/core/GroundQuery.h"
#include "atoll/core/TriangleMesh.h"
#include "atoll/erosion/Emitter.h"
#include "atoll/erosion/Emitters.h"
#include "atoll/erosion/ErosionParams.h"
#include "atoll/flow/FlowField.h"
#include "atoll/io/JsonFields.h"
#include "atoll/terrain/BinaryVoxels.h"
#include "atoll/terrain/DensityVoxels.h"
#include "atoll/terrain/ErodibleTerrain.h"
#include "atoll/terrain/HeightFieldTerrain.h"
#include "atoll/terrain/ImplicitTerrain.h"
#include "atoll/terrain/LayeredTerrain.h"
#include "atoll/terrain/MeshTerrain.h"

namespace Atoll::io::erosion_section {

using json_fields::json;

inline constexpr double kMaxSpeed = 1e5;             // flow speeds and scales [m/s]
inline constexpr double kMaxFluidCellSteps = 2.5e8;  // Stable Fluids work: cells x steps
// Memory of one sample or voxel through a run, results and files included [bytes].
inline constexpr double kBytesPerSample = 64.0;
inline constexpr double kBytesPerVoxel = 40.0;
inline constexpr double kBytesPerTriangle = 160.0;  // Embree's scene, the mesh, its per-vertex records

inline Vec3 vec3(const json& j, const std::string& path) { return json_fields::vector3(j, path); }
inline std::vector<Vec3> vec3s(const json& j, const std::string& path) { return json_fields::vectors3(j, path); }

// The length of a polyline [m].
template <class V>
inline double polylineLength(const std::vector<V>& pts) {
  double l = 0.0;
  for (std::size_t k = 1; k < pts.size(); ++k) l += glm::length(pts[k] - pts[k - 1]);
  return l;
}

// Reads a file the scene names at `field`: its errors say which field named it.
template <class F>
inline auto fileAt(const std::string& field, F&& read) -> decltype(read()) {
  try {
    return read();
  } catch (const IoError& e) {
    throw IoError(field + ": " + e.what());
  } catch (const InputError& e) {
    throw InputError(field, e.what());
  }
}

// Everything built for one run; the terrain is owned here, the typed pointer tells its kind.
struct Built {
  std::string representation;
  std::unique_ptr<terrain::ErodibleTerrain> ground;  // until the setup owns it
  terrain::ErodibleTerrain* view = nullptr;          // the terrain, wherever it is owned
  terrain::HeightFieldTerrain* heightField = nullptr;
  terrain::LayeredTerrain* layered = nullptr;
  terrain::DensityVoxels* densityVoxels = nullptr;
  terrain::BinaryVoxels* binaryVoxels = nullptr;
  terrain::ImplicitTerrain* implicit = nullptr;
  terrain::MeshTerrain* mesh = nullptr;
  std::optional<Grid<float>> heights;  // the initial heights, when the terrain came from a height field
  Grid3Geometry voxels;                // sampling of volumetric results
};

// Field readers (Fields.cpp); every error names `path`.
/// Height of the ground under (x, y): marches down the terrain's column.
double groundHeightAt(const GroundQuery& g, double x, double y);
/// A position [m] within the world's extent.
double coordinateAt(const json& v, const std::string& path);
/// A length [m] in (0, kMaxLength], or [0, kMaxLength] when zero is allowed.
double lengthAt(const json& v, const std::string& path, bool zeroAllowed = false);
/// A point [x, y, z] [m] within the world's extent.
Vec3 positionAt(const json& v, const std::string& path);
/// The "points" of a stroke at `path`: [[x, y, z], ...] [m] within the world's extent.
std::vector<Vec3> strokePoints(const json& o, const std::string& path);
/// The "area" [[x0, y0], [x1, y1]] of an emitter, the terrain's bounds when absent.
erosion::AreaXY areaOf(const json& e, const std::string& path, const Box3& box);

// The terrain (Terrain.cpp).
/// The terrain "terrain" describes: its representation, built from a mesh or from initial heights.
Built buildTerrain(const json& t, const Grid<float>* given, const TriangleMesh* givenMesh, std::uint64_t seed, double waterLevel);
/// Refuses a run whose particles could change more cells or voxels than limits::kMaxContactWork.
void checkContactWork(const erosion::ErosionParams& P, const Built& b);
/// Heights of the top surface of the terrain as it is now.
Grid<float> surfaceHeights(const Built& b);

// The emitter (Emitters.cpp).
/// The emitter "emitter" describes, placed on the terrain.
std::unique_ptr<erosion::Emitter> buildEmitter(const json& e, const terrain::ErodibleTerrain& g, double waterLevel);

// The flows (Flows.cpp).
/// "refresh_every": k rebuilds a medium's flow every k iterations (0: never); removes the key.
int refreshInterval(json& f, const std::string& p);
/// The flow of one medium at `p` ("erosion.flow.air"), null for none.
std::unique_ptr<flow::FlowField> buildFlow(const json& f, const std::string& p, const Built& b, double waterLevel);

}  // namespace Atoll::io::erosion_section
