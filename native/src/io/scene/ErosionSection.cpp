#include "atoll/io/scene/ErosionSection.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>

#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"
#include "atoll/core/Random.h"
#include "atoll/erosion/Emitters.h"
#include "atoll/erosion/InitialTerrains.h"
#include "atoll/flow/FlowFields.h"
#include "atoll/io/ErosionParamsJson.h"
#include "atoll/io/JsonFields.h"
#include "atoll/io/Ply.h"
#include "atoll/io/Presets.h"
#include "atoll/io/Vdb.h"
#include "atoll/mesh/HeightFieldMesh.h"
#include "atoll/terrain/BinaryVoxels.h"
#include "atoll/terrain/DensityVoxels.h"
#include "atoll/terrain/HeightFieldTerrain.h"
#include "atoll/terrain/ImplicitTerrain.h"
#include "atoll/terrain/LayeredTerrain.h"
#include "atoll/terrain/MeshTerrain.h"

namespace Atoll::io {
namespace {

using namespace erosion;

using nlohmann::json;
using namespace json_fields;

using limits::kMaxVoxels;
using namespace flow;
constexpr double kMaxSpeed = 1e5;             // flow speeds and scales [m/s]
constexpr double kMaxFluidCellSteps = 2.5e8;  // Stable Fluids work: cells x steps

Vec3 vec3(const json& j, const std::string& path) { return vector3(j, path); }
std::vector<Vec3> vec3s(const json& j, const std::string& path) { return vectors3(j, path); }

// Memory of one sample or voxel through a run, results and files included [bytes].
constexpr double kBytesPerSample = 64.0;
constexpr double kBytesPerVoxel = 40.0;
constexpr double kBytesPerTriangle = 160.0;  // Embree's scene, the mesh, its per-vertex records

// The length of a polyline [m].
template <class V>
double polylineLength(const std::vector<V>& pts) {
  double l = 0.0;
  for (std::size_t k = 1; k < pts.size(); ++k) l += glm::length(pts[k] - pts[k - 1]);
  return l;
}

// Reads a file the scene names at `field`: its errors say which field named it.
template <class F>
auto fileAt(const std::string& field, F&& read) -> decltype(read()) {
  try {
    return read();
  } catch (const IoError& e) {
    throw IoError(field + ": " + e.what());
  } catch (const InputError& e) {
    throw InputError(field, e.what());
  }
}

// A sub-object whose "kind" changed is replaced, not merged: its old keys belong to the old kind.
void replaceIfKindChanged(json& target, const json& patch) {
  if (patch.is_object() && patch.contains("kind") && target.is_object() && target.value("kind", "") != patch["kind"])
    target = json::object();
}

// The preset with the section's overrides applied (RFC 7386 merge patch).
json resolve(const json& s, std::optional<std::uint64_t> documentSeed) {
  const std::string p = "erosion";
  if (!s.is_object()) throw InputError(p, "must be an object, got " + shown(s));
  for (const char* k : {"terrain", "emitter", "flow"})
    if (s.contains(k) && !s[k].is_object()) throw InputError(p + "." + k, "must be an object, got " + shown(s[k]));
  if (s.contains("flow"))
    for (const char* medium : {"air", "water"})
      if (s["flow"].contains(medium) && !s["flow"][medium].is_object() && !s["flow"][medium].is_null())
        throw InputError(p + ".flow." + medium, "must be an object or null, got " + shown(s["flow"][medium]));
  allowKeys(
      s, p,
      {"preset", "terrain", "emitter", "flow", "particle", "air", "water", "water_level", "gravity", "particles", "iterations",
       "time_step", "max_steps", "max_bounces", "rest_speed", "deposit_on_settle", "seed", "record_trajectories"});
  const std::string name = s.contains("preset") ? text(s["preset"], p + ".preset") : "rain";
  json merged = json::parse(erosionPresetJson(name));
  json params = json::object();
  for (const auto& [k, v] : s.items())
    if (k != "preset" && k != "terrain" && k != "emitter" && k != "flow") params[k] = v;
  if (s.contains("emitter")) replaceIfKindChanged(merged["emitter"], s["emitter"]);
  if (s.contains("flow") && s["flow"].is_object())
    for (const char* medium : {"air", "water"})
      if (s["flow"].contains(medium)) replaceIfKindChanged(merged["flow"][medium], s["flow"][medium]);
  json patch = {{"erosion", params}};
  for (const char* k : {"terrain", "emitter", "flow"})
    if (s.contains(k)) patch[k] = s[k];
  merged.merge_patch(patch);
  if (s.contains("flow")) allowKeys(s["flow"], p + ".flow", {"air", "water"});
  // The document's seed is the section's unless it gives its own (scene version 2).
  if (documentSeed && !(s.contains("seed") && !s["seed"].is_null())) merged["erosion"]["seed"] = *documentSeed;
  return merged;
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

// Density of the ground under a height field, on voxels of the height grid's spacing.
VoxelBlock voxelise(const Grid<float>& h, double voxel, int nz, double bottom) {
  const GridGeometry& g = h.geometry();
  Grid3Geometry v{g.nx, g.ny, nz, Vec3(g.origin.x, g.origin.y, bottom), voxel};
  if (double(v.nx) * v.ny * v.nz > kMaxVoxels)
    throw InputError("erosion.terrain.cells",
                     "the terrain needs " + valueText(double(v.nx) * v.ny * v.nz) + " voxels, at most 2^27 (134217728)");
  limits::requireMemory(
      double(v.nx) * v.ny * v.nz * kBytesPerVoxel, "erosion.terrain.cells",
      "a voxel terrain of " + std::to_string(v.nx) + " x " + std::to_string(v.ny) + " x " + std::to_string(v.nz) + " voxels");
  VoxelBlock b{Grid3<float>(v, 0.0f), Grid3<float>(v, 1.0f)};
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const double z = bottom + k * voxel;
        b.density(i, j, k) = static_cast<float>(std::clamp((h(i, j) - z) / voxel + 0.5, 0.0, 1.0));
      }
  return b;
}

// A triangle-mesh terrain; the ground is sampled for flows on ~128 columns along its longer side.
void buildMeshTerrain(Built& b, TriangleMesh m, const std::string& field, const std::string& what = "the mesh") {
  const double triangles = double(m.triangles.size()) / 3.0;
  if (triangles > limits::kMaxMeshTriangles)
    throw InputError(field,
                     what + " has " + valueText(triangles) + " triangles, at most " + valueText(limits::kMaxMeshTriangles));
  limits::requireMemory(triangles * kBytesPerTriangle, field, "a mesh terrain of " + valueText(triangles) + " triangles");
  for (std::size_t k = 0; k < m.positions.size(); ++k)
    if (!(std::abs(m.positions[k]) <= limits::kWorldExtent))
      throw InputError(field, what + ": vertex " + std::to_string(k / 3) + " has a coordinate " + valueText(m.positions[k]) +
                                  " outside ±1e+07 m (the world's extent)");
  std::unique_ptr<terrain::MeshTerrain> mt;
  try {
    mt = std::make_unique<terrain::MeshTerrain>(std::move(m));
  } catch (const InputError& e) {  // the mesh's own complaint, placed at the scene's field
    if (field == "mesh") throw;
    throw InputError(field, what + ": " + e.what());
  }
  const Box3 box = mt->bounds();
  const double step = std::max(box.max.x - box.min.x, box.max.y - box.min.y) / 128.0;
  if (!(step > 0.0)) throw InputError(field, what + " has no horizontal extent");
  b.voxels = {limits::clampedCeil((box.max.x - box.min.x) / step, 2, 129),
              limits::clampedCeil((box.max.y - box.min.y) / step, 2, 129), 2, box.min, step};
  b.mesh = mt.get();
  b.ground = std::move(mt);
}

// A mesh terrain from the mesh the pipeline gives, or from the PLY file the scene names.
void buildGivenMesh(Built& b, const json& t, const TriangleMesh* givenMesh, const std::string& p) {
  if (givenMesh) {
    buildMeshTerrain(b, *givenMesh, "mesh");
  } else {
    const std::string path = text(t["mesh"], p + ".mesh");
    const PlyMesh ply = fileAt(p + ".mesh", [&] { return readPly(path); });
    if (ply.verticesPerFace != 3)
      throw InputError(p + ".mesh", "the PLY file '" + path + "' must hold triangles, it holds quads");
    buildMeshTerrain(b, TriangleMesh{ply.positions, ply.faceIndices}, p + ".mesh", "the mesh of '" + path + "'");
  }
}

// "cells": [nx, ny] or [nx, ny, nz], each in [2, kMaxGridSide]; 100 x 100 when absent.
std::vector<int> terrainCells(const json& t, const std::string& p) {
  std::vector<int> cells;
  ifPresent(t, "cells", [&](const json& v) {
    if (!v.is_array() || v.size() < 2 || v.size() > 3)
      throw InputError(p + ".cells", "must be [nx, ny] or [nx, ny, nz], got " +
                                         (v.is_array() ? std::to_string(v.size()) + " values" : shown(v)));
    for (std::size_t k = 0; k < v.size(); ++k) {
      const std::string q = p + ".cells[" + std::to_string(k) + "]";
      cells.push_back(integer(v[k], q));
      if (cells.back() < 2 || cells.back() > limits::kMaxGridSide)
        throw InputError(q, "must be in [2, " + std::to_string(limits::kMaxGridSide) + "], got " + std::to_string(cells.back()));
    }
  });
  if (cells.empty()) cells = {100, 100};
  return cells;
}

// "cell_size" [m] (1 when absent), the terrain it makes within the world's extent.
double terrainCellSize(const json& t, const std::vector<int>& cells, const std::string& p) {
  const double cell = t.contains("cell_size") ? number(t["cell_size"], p + ".cell_size") : 1.0;
  limits::requireLength(cell, p + ".cell_size");
  const double extent = *std::max_element(cells.begin(), cells.end()) * cell;
  if (extent > limits::kWorldExtent)
    throw InputError(p + ".cell_size", valueText(cell) + " m cells make the terrain " + valueText(extent) +
                                           " m wide, at most 1e+07 m (the world's extent)");
  return cell;
}

// The samples and memory the terrain needs and, before the initial heights are made, the least a
// volumetric or mesh form of them needs. Heights voxelised keep two voxels below their lowest
// and four above their highest sample.
void checkTerrainSize(const std::vector<int>& cells, const std::string& representation, const std::string& p) {
  if (double(cells[0]) * cells[1] > limits::kMaxGridSamples)
    throw InputError(p + ".cells", "the terrain needs " + valueText(double(cells[0]) * cells[1]) + " samples, at most " +
                                       valueText(limits::kMaxGridSamples));
  limits::requireMemory(double(cells[0]) * cells[1] * kBytesPerSample, p + ".cells",
                        "a terrain of " + std::to_string(cells[0]) + " x " + std::to_string(cells[1]) + " samples");
  const bool volumetric = representation == "density_voxels" || representation == "binary_voxels";
  const double columns = double(cells[0]) * cells[1];
  const int leastLayers = cells.size() == 3 ? cells[2] : (volumetric ? 8 : 2);
  if ((volumetric || representation == "implicit") && columns * leastLayers > kMaxVoxels)
    throw InputError(p + ".cells", "a " + representation + " terrain of " + std::to_string(cells[0]) + " x " +
                                       std::to_string(cells[1]) + " columns needs more than 2^27 (134217728) voxels");
  if (representation == "mesh" && 4.0 * columns > limits::kMaxMeshTriangles)
    throw InputError(p + ".cells", "a mesh terrain of " + std::to_string(cells[0]) + " x " + std::to_string(cells[1]) +
                                       " samples has more than " + valueText(limits::kMaxMeshTriangles) + " triangles");
}

// Initial heights (all representations but native voxel blocks) into b.heights: the given ones,
// or the initial kind's. Returns whether the terrain is rather a native voxel block of that kind.
bool initialHeights(Built& b, const Grid<float>* given, const std::string& initial, const std::vector<int>& cells, double cell,
                    std::uint64_t seed, bool volumetric) {
  bool nativeVoxels = false;
  if (given) {
    b.heights = *given;
  } else if (initial == "island") {  // the pipeline gives the island's heights where the scene has one
    throw InputError("erosion.terrain.initial", "'island' needs an \"island\" section in the scene");
  } else if (volumetric) {
    const auto kinds = voxelKinds();
    nativeVoxels = std::find(kinds.begin(), kinds.end(), initial) != kinds.end() && cells.size() == 3;
    if (!nativeVoxels) b.heights = initialHeightField(initial, cells[0], cells[1], cell, seed);
  } else {
    b.heights = initialHeightField(initial, cells[0], cells[1], cell, seed);
  }
  return nativeVoxels;
}

void buildHeightField(Built& b) {
  auto hf = std::make_unique<terrain::HeightFieldTerrain>(*b.heights);
  b.heightField = hf.get();
  b.ground = std::move(hf);
}

// Rock under a sand layer of "sand_thickness" [m] (2 when absent), on a base 1 m below the
// lowest sample.
void buildLayered(Built& b, const json& t, const std::string& p) {
  const double sand = t.contains("sand_thickness") ? number(t["sand_thickness"], p + ".sand_thickness") : 2.0;
  limits::requireLength(sand, p + ".sand_thickness", true);
  const Grid<float>& h = *b.heights;
  const float lowest = *std::min_element(h.values().begin(), h.values().end());
  Grid<float> base(h.geometry(), lowest - 1.0f);
  terrain::LayerGrid rock{0, Grid<float>(h.geometry())}, sandLayer{1, Grid<float>(h.geometry())};
  for (std::size_t k = 0; k < h.size(); ++k) {
    const double total = h.data()[k] - base.data()[k];
    sandLayer.thickness.data()[k] = static_cast<float>(std::min(sand, total));
    rock.thickness.data()[k] = static_cast<float>(total - sandLayer.thickness.data()[k]);
  }
  auto lt = std::make_unique<terrain::LayeredTerrain>(
      std::move(base), std::vector<terrain::Material>{{"rock", 2.0}, {"sand", 0.5}, {"sediment", 0.3}},
      std::vector<terrain::LayerGrid>{rock, sandLayer}, 2);
  b.layered = lt.get();
  b.ground = std::move(lt);
}

// The density of a voxel terrain: the initial kind's own block, or the initial heights
// voxelised between two voxels below the lowest of them and the water level and four voxels
// (and a quarter of the relief) above the highest.
VoxelBlock voxelBlock(const Built& b, bool nativeVoxels, const std::string& initial, const std::vector<int>& cells, double cell,
                      std::uint64_t seed, double waterLevel) {
  if (nativeVoxels) return initialVoxels(initial, cells[0], cells[1], cells[2], cell, seed);
  const Grid<float>& h = *b.heights;
  const auto [lo, hi] = std::minmax_element(h.values().begin(), h.values().end());
  const double voxel = h.geometry().cellSize.x;
  const double bottom = std::min<double>(*lo, waterLevel) - 2.0 * voxel;
  const double top = std::max<double>(*hi, waterLevel) + 0.25 * (*hi - *lo) + 4.0 * voxel;
  const int nz = cells.size() == 3 ? cells[2] : limits::clampedCeil((top - bottom) / voxel, 2, 4096);
  return voxelise(h, voxel, std::clamp(nz, 2, 4096), bottom);
}

void buildDensityVoxels(Built& b, VoxelBlock block) {
  b.voxels = block.density.geometry();
  auto dv = std::make_unique<terrain::DensityVoxels>(std::move(block.density), std::move(block.hardness));
  b.densityVoxels = dv.get();
  b.ground = std::move(dv);
}

// Occupied where the density is above one half.
void buildBinaryVoxels(Built& b, VoxelBlock block) {
  b.voxels = block.density.geometry();
  Grid3<std::uint8_t> occupancy(b.voxels, 0);
  for (std::size_t k = 0; k < occupancy.size(); ++k) occupancy.data()[k] = block.density.data()[k] > 0.5f ? 1 : 0;
  auto bv =
      std::make_unique<terrain::BinaryVoxels>(std::move(occupancy), terrain::BinaryVoxelParams{}, std::move(block.hardness));
  b.binaryVoxels = bv.get();
  b.ground = std::move(bv);
}

// A mesh terrain: the solid under the initial heights.
void buildMeshFromHeights(Built& b, const std::string& p) {
  const Grid<float>& h = *b.heights;
  const auto [lo, hi] = std::minmax_element(h.values().begin(), h.values().end());
  const double triangles = 2.0 * (h.nx() - 1.0) * (h.ny() - 1.0) * 2.0 + 4.0 * (h.nx() + h.ny());
  if (triangles > limits::kMaxMeshTriangles)
    throw InputError(p + ".cells", "a mesh terrain of " + std::to_string(h.nx()) + " x " + std::to_string(h.ny()) +
                                       " samples has " + valueText(triangles) + " triangles, at most " +
                                       valueText(limits::kMaxMeshTriangles));
  buildMeshTerrain(b, mesh::heightFieldSolid(h, *lo - std::max(0.5 * (*hi - *lo), 20.0 * h.geometry().cellSize.x)), p);
}

// An implicit terrain: the signed distance of the initial heights, in a box around them.
void buildImplicit(Built& b, const std::string& p, const std::string& initial) {
  terrain::Sdf base;
  Box3 box;
  if (b.heights) {
    const Grid<float>& h = *b.heights;
    const auto [lo, hi] = std::minmax_element(h.values().begin(), h.values().end());
    const GridGeometry& g = h.geometry();
    base = terrain::Sdf::heightField(h);
    box = {Vec3(g.origin.x, g.origin.y, *lo - std::max(0.5 * (*hi - *lo), 20.0 * g.cellSize.x)),
           Vec3(g.position(g.nx - 1, g.ny - 1).x, g.position(g.nx - 1, g.ny - 1).y, *hi + 0.5 * (*hi - *lo) + 10.0)};
    b.voxels = {g.nx, g.ny, limits::clampedCeil((box.max.z - box.min.z) / g.cellSize.x, 2, 1024), box.min, g.cellSize.x};
    if (double(b.voxels.nx) * b.voxels.ny * b.voxels.nz > kMaxVoxels)
      throw InputError(p + ".cells", "the implicit terrain's result volume needs " +
                                         valueText(double(b.voxels.nx) * b.voxels.ny * b.voxels.nz) + " voxels, at most 2^27");
  } else {
    throw InputError(p + ".initial", "'" + initial + "' has no implicit form; use a height-field kind or 'island'");
  }
  auto it = std::make_unique<terrain::ImplicitTerrain>(std::move(base), box);
  b.implicit = it.get();
  b.ground = std::move(it);
}

// The terrain of the scene: its representation, built from a mesh or from initial heights.
Built buildTerrain(const json& t, const Grid<float>* given, const TriangleMesh* givenMesh, std::uint64_t seed,
                   double waterLevel) {
  const std::string p = "erosion.terrain";
  allowKeys(t, p, {"representation", "cells", "cell_size", "initial", "sand_thickness", "headroom", "mesh"});
  Built b;
  b.representation = t.contains("representation") ? text(t["representation"], p + ".representation") : "height_field";
  if (b.representation == "mesh" && (givenMesh || t.contains("mesh"))) {
    buildGivenMesh(b, t, givenMesh, p);
    return b;
  }
  const std::string initial = t.contains("initial") ? text(t["initial"], p + ".initial") : "mountains";
  const std::vector<int> cells = terrainCells(t, p);
  const double cell = terrainCellSize(t, cells, p);
  checkTerrainSize(cells, b.representation, p);
  const std::string& r = b.representation;
  const bool volumetric = r == "density_voxels" || r == "binary_voxels";
  const bool nativeVoxels = initialHeights(b, given, initial, cells, cell, seed, volumetric);
  if (r == "height_field") {
    buildHeightField(b);
  } else if (r == "layered") {
    buildLayered(b, t, p);
  } else if (r == "density_voxels") {
    buildDensityVoxels(b, voxelBlock(b, nativeVoxels, initial, cells, cell, seed, waterLevel));
  } else if (r == "binary_voxels") {
    buildBinaryVoxels(b, voxelBlock(b, nativeVoxels, initial, cells, cell, seed, waterLevel));
  } else if (r == "mesh") {
    buildMeshFromHeights(b, p);
  } else if (r == "implicit") {
    buildImplicit(b, p, initial);
  } else {
    throw InputError(
        p + ".representation",
        "'" + b.representation + "' is not one of height_field, layered, density_voxels, binary_voxels, implicit, mesh");
  }
  return b;
}

// Height of the ground under (x, y): marches down the terrain's column.
double groundHeightAt(const GroundQuery& g, double x, double y) {
  const Box3 box = g.bounds();
  const auto hit = g.intersect(Vec3(x, y, box.max.z - 1e-6), Vec3(x, y, box.min.z + 1e-6));
  return hit ? hit->point.z : box.min.z;
}

// A position [m] within the world's extent.
double coordinateAt(const json& v, const std::string& path) {
  const double x = number(v, path);
  limits::requireCoordinate(x, path);
  return x;
}

// A length [m] in (0, kMaxLength], or [0, kMaxLength] when zero is allowed.
double lengthAt(const json& v, const std::string& path, bool zeroAllowed = false) {
  const double x = number(v, path);
  limits::requireLength(x, path, zeroAllowed);
  return x;
}

Vec3 positionAt(const json& v, const std::string& path) {
  const Vec3 x = vec3(v, path);
  limits::requirePoint(x, path);
  return x;
}

// The "points" of a stroke at `path`: [[x, y, z], …] [m] within the world's extent.
std::vector<Vec3> strokePoints(const json& o, const std::string& path) {
  if (!o.contains("points")) throw InputError(path + ".points", "is missing");
  std::vector<Vec3> points = vec3s(o["points"], path + ".points");
  for (std::size_t k = 0; k < points.size(); ++k) limits::requirePoint(points[k], path + ".points[" + std::to_string(k) + "]");
  return points;
}

AreaXY areaOf(const json& e, const std::string& path, const Box3& box) {
  AreaXY area{{box.min.x, box.min.y}, {box.max.x, box.max.y}};
  ifPresent(e, "area", [&](const json& v) {
    if (!v.is_array() || v.size() != 2) throw InputError(path + ".area", "must be [[x0, y0], [x1, y1]], got " + shown(v));
    area = {point(v[0], path + ".area[0]"), point(v[1], path + ".area[1]")};
    limits::requirePoint(area.min, path + ".area[0]");
    limits::requirePoint(area.max, path + ".area[1]");
  });
  return area;
}

// A source that stays at a height above the ground below it as the ground changes (a river
// spring, a crater): the height is looked up at every emission, from the current terrain.
class AboveGroundSource final : public Emitter {
 public:
  // aboveGround and jitter come checked, as the reader reads them (coordinateAt, lengthAt).
  AboveGroundSource(Vec2 xy, double aboveGround, double jitter, Vec3 velocity, double spread)
      : xy_(xy), above_(aboveGround), jitter_(jitter), velocity_(velocity), spread_(spread) {
    limits::requireRange(spread_, 0.0, 1e5, "erosion.emitter.spread");
  }
  Emission emit(const GroundQuery& g, std::uint64_t seed, int iteration, int index) const override {
    RandomStream r(seed, static_cast<std::uint64_t>(iteration), static_cast<std::uint64_t>(index) ^ 0xab0e9c0u);
    Vec3 offset(0.0);
    if (jitter_ > 0.0) {
      do offset = Vec3(r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-1, 1));
      while (glm::dot(offset, offset) > 1.0);
      offset *= jitter_;
    }
    const double x = xy_.x + offset.x, y = xy_.y + offset.y;
    Vec3 p(x, y, groundHeightAt(g, x, y) + above_ + std::abs(offset.z));
    if (g.inside(p) || !g.bounds().contains(p)) p = Vec3(std::numeric_limits<double>::quiet_NaN());
    // an eruption or a spring spreads its particles: a random horizontal velocity up to `spread`
    const double angle = r.uniform(0.0, 2.0 * 3.141592653589793), speed = spread_ * std::sqrt(r.uniform());
    return {p, velocity_ + Vec3(speed * std::cos(angle), speed * std::sin(angle), 0.0)};
  }

 private:
  Vec2 xy_;
  double above_, jitter_;
  Vec3 velocity_;
  double spread_;
};

// Rain over an area (eq. 5.1 particles from above), by default just above the highest ground.
std::unique_ptr<Emitter> rainEmitter(const json& e, const std::string& p, const terrain::ErodibleTerrain& g, const Box3& box,
                                     double waterLevel) {
  allowKeys(e, p, {"kind", "area", "altitude", "height_above_water", "velocity"});
  RainEmitterParams r;
  r.area = areaOf(e, p, box);
  ifPresent(e, "altitude", [&](const json& v) { r.altitude = coordinateAt(v, p + ".altitude"); });
  ifPresent(e, "height_above_water", [&](const json& v) {
    r.altitude = waterLevel + coordinateAt(v, p + ".height_above_water");
    limits::requireCoordinate(*r.altitude, p + ".height_above_water");
  });
  if (!r.altitude) {  // just above the highest ground: drops reach it in a few seconds
    double top = box.min.z;
    for (int j = 0; j < 32; ++j)
      for (int i = 0; i < 32; ++i)
        top = std::max(top, groundHeightAt(g, box.min.x + (i + 0.5) / 32 * (box.max.x - box.min.x),
                                           box.min.y + (j + 0.5) / 32 * (box.max.y - box.min.y)));
    r.altitude = std::min(box.max.z - 1e-6, top + 0.05 * (box.max.z - box.min.z) + 1.0);
  }
  ifPresent(e, "velocity", [&](const json& v) { r.initialVelocity = vec3(v, p + ".velocity"); });
  return within(p, [&] { return std::unique_ptr<Emitter>(std::make_unique<RainEmitter>(std::move(r))); });
}

// A spring or crater: a point on the ground, or one that stays above the ground as it changes.
std::unique_ptr<Emitter> sourceEmitter(const json& e, const std::string& p, const terrain::ErodibleTerrain& g) {
  allowKeys(e, p, {"kind", "position", "above_ground", "jitter", "velocity", "spread"});
  SourceEmitterParams s;
  if (!e.contains("position")) throw InputError(p + ".position", "is missing");
  const json& pos = e["position"];
  if (pos.is_array() && pos.size() == 2) {
    const Vec2 xy = point(pos, p + ".position");
    limits::requirePoint(xy, p + ".position");
    s.position = Vec3(xy.x, xy.y, groundHeightAt(g, xy.x, xy.y));
  } else {
    s.position = positionAt(pos, p + ".position");
  }
  ifPresent(e, "jitter", [&](const json& v) { s.jitterRadius = lengthAt(v, p + ".jitter", true); });
  ifPresent(e, "velocity", [&](const json& v) { s.initialVelocity = vec3(v, p + ".velocity"); });
  if (e.contains("above_ground"))
    return std::make_unique<AboveGroundSource>(
        Vec2{s.position.x, s.position.y}, coordinateAt(e["above_ground"], p + ".above_ground"), s.jitterRadius, s.initialVelocity,
        e.contains("spread") ? number(e["spread"], p + ".spread") : 0.0);
  return within(p, [&] { return std::unique_ptr<Emitter>(std::make_unique<SourceEmitter>(s)); });
}

// Waves: particles in a band of the sea along the coast, pushed towards it.
std::unique_ptr<Emitter> coastEmitter(const json& e, const std::string& p, const Box3& box, double waterLevel) {
  allowKeys(e, p, {"kind", "area", "band", "depth", "speed", "velocity"});
  CoastEmitterParams c;
  c.waterLevel = waterLevel;
  if (e.contains("area")) c.area = areaOf(e, p, box);
  ifPresent(e, "band", [&](const json& v) { c.band = lengthAt(v, p + ".band", true); });
  ifPresent(e, "depth", [&](const json& v) { c.depth = coordinateAt(v, p + ".depth"); });
  ifPresent(e, "speed", [&](const json& v) { c.speed = number(v, p + ".speed"); });
  ifPresent(e, "velocity", [&](const json& v) { c.velocity = vec3(v, p + ".velocity"); });
  return within(p, [&] { return std::unique_ptr<Emitter>(std::make_unique<CoastEmitter>(c)); });
}

// Particles released just above every part of the ground in an area, along its normal.
std::unique_ptr<Emitter> surfaceEmitter(const json& e, const std::string& p, const Box3& box) {
  allowKeys(e, p, {"kind", "area", "offset", "normal_speed", "velocity"});
  SurfaceEmitterParams s;
  if (e.contains("area")) s.area = areaOf(e, p, box);
  ifPresent(e, "offset", [&](const json& v) { s.offset = coordinateAt(v, p + ".offset"); });
  ifPresent(e, "normal_speed", [&](const json& v) { s.normalSpeed = number(v, p + ".normal_speed"); });
  ifPresent(e, "velocity", [&](const json& v) { s.initialVelocity = vec3(v, p + ".velocity"); });
  return within(p, [&] { return std::unique_ptr<Emitter>(std::make_unique<SurfaceEmitter>(s)); });
}

// Particles released along a drawn stroke.
std::unique_ptr<Emitter> strokeEmitter(const json& e, const std::string& p) {
  allowKeys(e, p, {"kind", "points", "jitter", "tangent_speed", "velocity"});
  StrokeEmitterParams s;
  s.points = strokePoints(e, p);
  ifPresent(e, "jitter", [&](const json& v) { s.jitterRadius = lengthAt(v, p + ".jitter", true); });
  ifPresent(e, "tangent_speed", [&](const json& v) { s.tangentSpeed = number(v, p + ".tangent_speed"); });
  ifPresent(e, "velocity", [&](const json& v) { s.initialVelocity = vec3(v, p + ".velocity"); });
  return within(p, [&] { return std::unique_ptr<Emitter>(std::make_unique<StrokeEmitter>(std::move(s))); });
}

std::unique_ptr<Emitter> buildEmitter(const json& e, const terrain::ErodibleTerrain& g, double waterLevel) {
  const std::string p = "erosion.emitter";
  if (!e.is_object() || !e.contains("kind")) throw InputError(p + ".kind", "is missing (rain, source, coast, surface or stroke)");
  const std::string kind = text(e["kind"], p + ".kind");
  const Box3 box = g.bounds();
  if (kind == "rain") return rainEmitter(e, p, g, box, waterLevel);
  if (kind == "source") return sourceEmitter(e, p, g);
  if (kind == "coast") return coastEmitter(e, p, box, waterLevel);
  if (kind == "surface") return surfaceEmitter(e, p, box);
  if (kind == "stroke") return strokeEmitter(e, p);
  throw InputError(p + ".kind", "'" + kind + "' is not an emitter (rain, source, coast, surface, stroke)");
}

// The most cells (2D terrains) or voxels the run can change, against limits::kMaxContactWork:
// every particle using all its ground contacts, each changing the cells of its ball.
void checkContactWork(const ErosionParams& P, const Built& b) {
  double cell = 0.0, cells = 0.0;
  int dims = 0;
  if ((b.heightField || b.layered) && b.heights) {
    const GridGeometry& g = b.heights->geometry();
    cell = std::min(g.cellSize.x, g.cellSize.y);
    cells = double(g.nx) * g.ny;
    dims = 2;
  } else if (b.densityVoxels || b.binaryVoxels) {
    cell = b.voxels.voxelSize;
    cells = double(b.voxels.nx) * b.voxels.ny * b.voxels.nz;
    dims = 3;
  }
  if (dims == 0 || !(cell > 0.0)) return;  // meshes and implicit terrains change a bounded set per contact
  const double radius = std::max(P.particle.radius, P.particle.radiusMax);
  const double ball = std::min(std::pow(2.0 * radius / cell + 1.0, dims), cells);
  const double contacts = double(P.particlesPerIteration) * P.iterations * P.maxBounces;
  if (contacts * ball > limits::kMaxContactWork) {
    const bool radiusIsTheCause = ball > 1000.0;
    throw InputError(radiusIsTheCause ? "erosion.particle.radius" : "erosion.particles",
                     valueText(contacts) +
                         " ground contacts at most (particles x iterations x max_bounces), each changing up to " +
                         valueText(ball) + " cells (a radius of " + valueText(radius) + " m on " + valueText(cell) +
                         " m cells), are " + valueText(contacts * ball) + " cell updates, more than " +
                         valueText(limits::kMaxContactWork) + "; use fewer particles or contacts, or a smaller radius");
  }
}

// Heights of the top surface of the terrain as it is now.
Grid<float> surfaceHeights(const Built& b) {
  if (b.heightField) return b.heightField->heights();
  if (b.layered) return b.layered->surface();
  if (b.heights && b.implicit) return *b.heights;
  const Grid3Geometry& v = b.voxels;
  GridGeometry g{v.nx, v.ny, {v.origin.x, v.origin.y}, {v.voxelSize, v.voxelSize}};
  Grid<float> h(g);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) h(i, j) = static_cast<float>(groundHeightAt(*b.view, g.position(i, j).x, g.position(i, j).y));
  return h;
}

// "refresh_every": k rebuilds a medium's flow every k iterations (0: never).
int refreshInterval(json& f, const std::string& p) {
  if (!f.is_object() || !f.contains("refresh_every")) return 0;
  const int k = integer(f["refresh_every"], p + ".refresh_every");
  if (k < 0 || k > limits::kMaxIterations)
    throw InputError(p + ".refresh_every", "must be 0 (never) or a number of iterations up to 1e4, got " + std::to_string(k));
  f.erase("refresh_every");
  return k;
}

// "uniform": the same velocity everywhere [m/s].
std::unique_ptr<FlowField> uniformFlow(const json& f, const std::string& p) {
  allowKeys(f, p, {"kind", "velocity"});
  if (!f.contains("velocity")) throw InputError(p + ".velocity", "is missing");
  return std::make_unique<UniformFlow>(vec3(f["velocity"], p + ".velocity"));
}

// "meander": the field of Table 5.1, speed * (0, sin(wavenumber * x), 0).
std::unique_ptr<FlowField> meanderFlow(const json& f, const std::string& p) {
  allowKeys(f, p, {"kind", "speed", "wavenumber"});
  const double wavenumber = f.contains("wavenumber") ? number(f["wavenumber"], p + ".wavenumber") : 1.0;
  const double speed = f.contains("speed") ? number(f["speed"], p + ".speed") : 1.0;
  limits::requireRange(wavenumber, -1e6, 1e6, p + ".wavenumber");
  limits::requireRange(speed, -kMaxSpeed, kMaxSpeed, p + ".speed");
  return std::make_unique<MeanderFlow>(wavenumber, speed);
}

// One flow stroke at `sp` ("….strokes[k]"): points, width (sigma) and speed within the limits, a
// spline of at most kMaxCurveSamples samples, two distinct points; `vertical` is the flow's
// vertical_width (sigma_z) [m].
FlowStroke flowStroke(const json& s, const std::string& sp, double vertical, const std::string& p) {
  allowKeys(s, sp, {"points", "width", "speed"});
  FlowStroke fs;
  fs.points = strokePoints(s, sp);
  ifPresent(s, "width", [&](const json& v) { fs.sigma = number(v, sp + ".width"); });
  ifPresent(s, "speed", [&](const json& v) { fs.speed = number(v, sp + ".speed"); });
  limits::requireLength(fs.sigma, sp + ".width");
  limits::requireRange(fs.speed, -kMaxSpeed, kMaxSpeed, sp + ".speed");
  // The stroke is resampled every quarter width along its length (in the scaled space).
  const double along = polylineLength(fs.points) * std::max(1.0, vertical > 0.0 ? fs.sigma / vertical : 1.0);
  if (along / (0.25 * fs.sigma) > limits::kMaxCurveSamples)
    throw InputError(sp + ".width", valueText(fs.sigma) + " m samples the " + valueText(along) + " m stroke " +
                                        valueText(along / (0.25 * fs.sigma)) + " times, at most " +
                                        valueText(limits::kMaxCurveSamples) + " (use a width of at least " +
                                        valueText(4.0 * along / limits::kMaxCurveSamples) + " m)");
  fs.verticalSigma = vertical;
  std::size_t distinct = fs.points.empty() ? 0 : 1;
  for (std::size_t i = 1; i < fs.points.size(); ++i)
    if (glm::length(fs.points[i] - fs.points[i - 1]) > 1e-9) ++distinct;
  if (distinct < 2) throw InputError(sp + ".points", "a flow stroke needs at least 2 distinct points");
  limits::requireLength(vertical, p + ".vertical_width", true);
  return fs;
}

// "strokes": eq. 2.3 in 3D around the strokes, rasterised over the terrain's bounds.
std::unique_ptr<FlowField> strokeFlow(const json& f, const std::string& p, const Built& b) {
  allowKeys(f, p, {"kind", "strokes", "vertical_width"});
  std::vector<FlowStroke> strokes;
  if (!f.contains("strokes")) throw InputError(p + ".strokes", "is missing");
  if (!f["strokes"].is_array()) throw InputError(p + ".strokes", "must be a list of strokes, got " + shown(f["strokes"]));
  const double vertical = f.contains("vertical_width") ? number(f["vertical_width"], p + ".vertical_width") : 0.0;
  for (std::size_t k = 0; k < f["strokes"].size(); ++k)
    strokes.push_back(flowStroke(f["strokes"][k], p + ".strokes[" + std::to_string(k) + "]", vertical, p));
  return within(p, [&] { return std::unique_ptr<FlowField>(std::make_unique<StrokeFlow>(strokes, b.view->bounds())); });
}

// "scales" of the terrain-warped wind: a non-empty list of {radius [m], weight, deviation}.
std::vector<WindScale> windScales(const json& v, const std::string& p) {
  if (!v.is_array() || v.empty()) throw InputError(p + ".scales", "must be a non-empty list of {radius, weight, deviation}");
  std::vector<WindScale> scales;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const std::string q = p + ".scales[" + std::to_string(k) + "]";
    if (!v[k].is_object()) throw InputError(q, "must be an object {radius, weight, deviation}, got " + shown(v[k]));
    allowKeys(v[k], q, {"radius", "weight", "deviation"});
    for (const char* key : {"radius", "weight", "deviation"})
      if (!v[k].contains(key)) throw InputError(q + "." + key, "is missing");
    scales.push_back({lengthAt(v[k]["radius"], q + ".radius"), number(v[k]["weight"], q + ".weight"),
                      number(v[k]["deviation"], q + ".deviation")});
    limits::requireRange(scales.back().weight, 0.0, 1e6, q + ".weight");
    limits::requireRange(scales.back().deviation, 0.0, 1e6, q + ".deviation");
  }
  return scales;
}

// "terrain_wind": the prevailing wind warped by the terrain as it is now (§3.5.3), sped up
// above the water level.
std::unique_ptr<FlowField> terrainWind(const json& f, const std::string& p, const Built& b, double waterLevel) {
  allowKeys(f, p, {"kind", "direction", "speed", "venturi", "scales"});
  TerrainWindParams w;
  const Vec2 dir = f.contains("direction") ? point(f["direction"], p + ".direction") : Vec2{1.0, 0.0};
  const double speed = f.contains("speed") ? number(f["speed"], p + ".speed") : 10.0;
  const double len = length(dir);
  if (!(len > 0.0)) throw InputError(p + ".direction", "must be a non-zero direction");
  w.prevailingWind = dir * (speed / len);
  ifPresent(f, "venturi", [&](const json& v) { w.venturi = number(v, p + ".venturi"); });
  w.referenceHeight = waterLevel;
  // The scales are lengths of the relief the wind turns around (Desertscape: 200 m and 50 m
  // hills), whatever the terrain's extent: metre-sized rocks do not deflect it.
  ifPresent(f, "scales", [&](const json& v) { w.scales = windScales(v, p); });
  limits::requireRange(speed, -kMaxSpeed, kMaxSpeed, p + ".speed");
  return within(p, [&] { return std::unique_ptr<FlowField>(std::make_unique<TerrainWindFlow>(surfaceHeights(b), w)); });
}

// "cells" of a Stable Fluids grid into c: [nx, ny, nz], each in [2, kMaxFluidCellsPerSide], at
// most kMaxFluidCells in all. Returns their number.
double readFluidCells(const json& f, const std::string& p, int c[3]) {
  ifPresent(f, "cells", [&](const json& v) {
    if (!v.is_array() || v.size() != 3) throw InputError(p + ".cells", "must be [nx, ny, nz]");
    for (int k = 0; k < 3; ++k) {
      const std::string q = p + ".cells[" + std::to_string(k) + "]";
      c[k] = integer(v[k], q);
      if (c[k] < 2 || c[k] > limits::kMaxFluidCellsPerSide)
        throw InputError(q, "must be in [2, " + std::to_string(limits::kMaxFluidCellsPerSide) + "], got " + std::to_string(c[k]));
    }
  });
  const double cells = double(c[0]) * c[1] * c[2];
  if (cells > limits::kMaxFluidCells)
    throw InputError(p + ".cells", valueText(cells) + " cells, at most " + valueText(limits::kMaxFluidCells));
  return cells;
}

// "stable_fluids": Stam's solver around the terrain, on cells over its bounds (below the water
// level for the water's flow), run to a quasi-steady field.
std::unique_ptr<FlowField> stableFluidsFlow(const json& f, const std::string& p, const Built& b, double waterLevel) {
  allowKeys(f, p, {"kind", "inflow", "cells", "steps"});
  StableFluidsParams s;
  if (!f.contains("inflow")) throw InputError(p + ".inflow", "is missing");
  s.inflowVelocity = vec3(f["inflow"], p + ".inflow");
  int c[3] = {32, 32, 8};
  const double fluidCells = readFluidCells(f, p, c);
  ifPresent(f, "steps", [&](const json& v) { s.steps = integer(v, p + ".steps"); });
  if (s.steps < 1 || s.steps > limits::kMaxFluidSteps)
    throw InputError(p + ".steps",
                     "must be in [1, " + std::to_string(limits::kMaxFluidSteps) + "], got " + std::to_string(s.steps));
  if (fluidCells * s.steps > kMaxFluidCellSteps)
    throw InputError(p + ".steps", std::to_string(s.steps) + " steps on " + valueText(fluidCells) + " cells are " +
                                       valueText(fluidCells * s.steps) + " cell updates, at most " +
                                       valueText(kMaxFluidCellSteps));
  const Box3 box = b.view->bounds();
  const double top = p.find(".water") != std::string::npos ? std::min(box.max.z, waterLevel) : box.max.z;
  const Vec3 size(box.max.x - box.min.x, box.max.y - box.min.y, top - box.min.z);
  const double voxel = std::max({size.x / c[0], size.y / c[1], size.z / c[2]});
  if (!(voxel > 0.0)) throw InputError(p, "the terrain has no extent below the water level to simulate in");
  const int cap = limits::kMaxFluidCellsPerSide;
  s.grid = {limits::clampedCeil(size.x / voxel, 2, cap), limits::clampedCeil(size.y / voxel, 2, cap),
            limits::clampedCeil(size.z / voxel, 2, cap), box.min + Vec3(0.5 * voxel), voxel};
  return within(p, [&] { return std::unique_ptr<FlowField>(std::make_unique<GridFlow>(StableFluids(s, *b.view).run())); });
}

// "vdb": a vector grid of a VDB file [m/s], times "scale".
std::unique_ptr<FlowField> vdbFlow(const json& f, const std::string& p) {
  allowKeys(f, p, {"kind", "path", "grid", "scale"});
  if (!f.contains("path")) throw InputError(p + ".path", "is missing");
  const std::string grid = f.contains("grid") ? text(f["grid"], p + ".grid") : "vel";
  const std::string path = text(f["path"], p + ".path");
  Grid3<Vec3> v = [&] {
    try {
      return readVdbVectorGrid(path, grid);
    } catch (const IoError& e) {  // about the grid the scene names, or about the file
      const std::string m = e.what();
      const bool aboutGrid = m.find("no grid named") != std::string::npos || m.find(" values, not a ") != std::string::npos;
      throw IoError((aboutGrid ? p + ".grid: " : p + ".path: ") + e.what());
    }
  }();
  if (f.contains("scale")) {
    const double s = number(f["scale"], p + ".scale");
    limits::requireRange(s, -kMaxSpeed, kMaxSpeed, p + ".scale");
    for (Vec3& x : v.values()) x *= s;
  }
  return within(p, [&] { return std::unique_ptr<FlowField>(std::make_unique<GridFlow>(std::move(v))); });
}

// The flow of one medium at `p` ("erosion.flow.air"), null for none.
std::unique_ptr<FlowField> buildFlow(const json& f, const std::string& p, const Built& b, double waterLevel) {
  if (f.is_null()) return nullptr;
  if (!f.is_object() || !f.contains("kind")) throw InputError(p + ".kind", "is missing");
  const std::string kind = text(f["kind"], p + ".kind");
  if (kind == "none") {
    allowKeys(f, p, {"kind"});
    return nullptr;
  }
  if (kind == "uniform") return uniformFlow(f, p);
  if (kind == "meander") return meanderFlow(f, p);
  if (kind == "strokes") return strokeFlow(f, p, b);
  if (kind == "terrain_wind") return terrainWind(f, p, b, waterLevel);
  if (kind == "stable_fluids") return stableFluidsFlow(f, p, b, waterLevel);
  if (kind == "vdb") return vdbFlow(f, p);
  throw InputError(p + ".kind",
                   "'" + kind + "' is not a flow (none, uniform, meander, strokes, terrain_wind, stable_fluids, vdb)");
}

}  // namespace

json resolveErosionSection(const json& section, std::optional<std::uint64_t> documentSeed) {
  return guardedErosion([&] {
    json merged = resolve(section, documentSeed);
    ErosionParams params;
    readErosionParams(merged["erosion"], "erosion", params);
    validateErosionParams(params);
    return merged;
  });
}

std::optional<std::string> erosionInput(const json& resolved) {
  const json& t = resolved.contains("terrain") && resolved["terrain"].is_object() ? resolved["terrain"] : json::object();
  const bool islandHeights = t.contains("initial") && t["initial"] == "island";
  const bool ownMesh = t.value("representation", json("height_field")) == "mesh" && t.contains("mesh");
  if (islandHeights && !ownMesh) return std::string("island");
  return std::nullopt;
}

ErosionSetup buildErosionSetup(const json& merged, const ErosionLinks& links, ErosionOutcome& out) {
  return guardedErosion([&] {
    ErosionSetup setup;
    readErosionParams(merged["erosion"], "erosion", setup.params);
    validateErosionParams(setup.params);
    const ErosionParams& params = setup.params;
    out.preset = merged.value("name", "");
    out.conservesMatter = merged.value("conserves_matter", true);
    out.sceneJson = merged.dump(2);
    auto b = std::make_shared<Built>(
        buildTerrain(merged.value("terrain", json::object()), links.heights, links.mesh, params.seed, params.waterLevel));
    b->view = b->ground.get();
    out.representation = b->representation;
    checkContactWork(params, *b);
    setup.voxels = b->voxels;
    setup.emitter = buildEmitter(merged.value("emitter", json::object()), *b->view, params.waterLevel);
    const json flow = merged.value("flow", json::object());
    const double waterLevel = params.waterLevel;
    for (auto [medium, name] : {std::pair{&setup.air, "air"}, std::pair{&setup.water, "water"}}) {
      json spec = flow.value(name, json());
      const std::string path = std::string("erosion.flow.") + name;
      medium->refreshEvery = refreshInterval(spec, path);
      medium->flow = buildFlow(spec, path, *b, waterLevel);
      // Rebuilt from the terrain as it is then; `b` shares the setup's lifetime and its view
      // points at the terrain the setup owns.
      medium->rebuild = [b, spec, path, waterLevel] { return buildFlow(spec, path, *b, waterLevel); };
    }
    setup.ground = std::move(b->ground);
    return setup;
  });
}

}  // namespace Atoll::io
