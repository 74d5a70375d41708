/// @file Terrain.cpp
/// @brief The terrain of an erosion section: its representation, from a mesh or from initial heights, and the checks of what a
/// run on it may cost.
#include "Readers.h"

#include <algorithm>
#include <cmath>

#include "atoll/core/Limits.h"
#include "atoll/erosion/InitialTerrains.h"
#include "atoll/io/Ply.h"
#include "atoll/mesh/HeightFieldMesh.h"

namespace Atoll::io::erosion_section {

using namespace erosion;
using namespace flow;
using namespace json_fields;

using limits::kMaxVoxels;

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

// "headroom" [m]: how high above the highest ground particles may fly before they count as lost
// (the top of the terrain's bounds); absent: the grid's diagonal.
std::optional<double> headroom(const json& t, const std::string& p) {
  if (!t.contains("headroom") || t["headroom"].is_null()) return std::nullopt;
  const double h = number(t["headroom"], p + ".headroom");
  limits::requireLength(h, p + ".headroom", true);
  return h;
}

void buildHeightField(Built& b, const json& t, const std::string& p) {
  auto hf = std::make_unique<terrain::HeightFieldTerrain>(*b.heights, std::nullopt, headroom(t, p));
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
      std::vector<terrain::LayerGrid>{rock, sandLayer}, 2, headroom(t, p));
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
  if (t.contains("headroom") && !t["headroom"].is_null() && r != "height_field" && r != "layered") {
    throw InputError(p + ".headroom", "only height_field and layered terrains have a headroom; the bounds of '" + r +
                                          "' are its grid or its mesh");
  }
  if (r == "height_field") {
    buildHeightField(b, t, p);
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
  const double contacts = double(P.particlesPerIteration) * P.iterations * erosion::contactLimit(P);
  if (contacts * ball > limits::kMaxContactWork) {
    const bool radiusIsTheCause = ball > 1000.0;
    throw InputError(radiusIsTheCause ? "erosion.particle.radius" : "erosion.particles",
                     valueText(contacts) +
                         " ground contacts at most (particles x iterations x contacts per particle), each changing up to " +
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

}  // namespace Atoll::io::erosion_section
