#pragma once
/// @file Vdb.h
/// @brief Sparse OpenVDB volumes of terrains.
#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "atoll/core/Grid.h"
#include "atoll/core/Grid3.h"
#include "atoll/core/Vec3.h"

namespace Atoll::io {

/// @brief Writes the ground of a height field as a density volume: a FloatGrid named
/// "density" (grid class left unknown, as OpenVDB would skip ZIP for a fog volume), 1 inside the ground (between `bottom` [m] and
/// the surface), 0 outside, and on the voxels cut by the surface or the bottom the fraction of the voxel's height lying inside
/// (an anti-aliasing ramp one voxel wide). Voxels are cubes of `voxelSize` [m]; voxel (a, b, c) is centred at world (origin.x +
/// a*voxelSize, origin.y + b*voxelSize, c*voxelSize), so voxel columns start on the grid's first sample and voxel centres lie at
/// whole multiples of voxelSize in Z. Columns cover the grid's extent and sample it bilinearly. The surface is clipped to at most
/// 2^24 voxels above `bottom`. Written with ZIP + active-mask compression only (no Blosc); deterministic.
/// @throws InputError if the grid is empty, a height or the cell size is not finite, the cell
///         size is not positive, voxelSize is not positive and finite, bottom is not finite,
///         or the volume would need more than 2^30 voxel columns.
/// @throws IoError if the file cannot be written or the write is short (the path is a
///         directory, the disk is full, EFBIG; message names the path and the reason). The
///         file is written in place: callers wanting atomic replacement write to a temporary
///         name and rename.
void writeHeightFieldVdb(const std::string& path, const Grid<float>& height, double voxelSize, double bottom);

/// @brief What one grid of a VDB file holds.
struct VdbGridSummary {
  std::string name;               ///< grid name
  std::string type;               ///< OpenVDB value type name, e.g. "float"
  uint64_t activeVoxelCount = 0;  ///< active voxels, tiles counted by the voxels they cover
  double voxelSize = 0.0;         ///< voxel edge along X [m]
  /// @brief Compression OpenVDB recorded for the grid in its "file_compression" metadata
  /// (e.g. "zip + active values"); empty when the file does not say.
  std::string compression;
  /// @brief World-space box [m] enclosing the cubes of all active voxels (not just their
  /// centres); all zero when no voxel is active.
  std::array<double, 3> worldMin{};
  std::array<double, 3> worldMax{};  ///< see worldMin
};

/// @brief Summary of a VDB file: its grids, in file order.
struct VdbSummary {
  std::vector<VdbGridSummary> grids;  ///< one entry per grid in the file
};

/// @brief Reads every grid of a VDB file and summarises it (for tests and tools).
/// @throws IoError if the file cannot be opened or read (message names the path).
VdbSummary readVdbSummary(const std::string& path);

/// @brief Writes dense voxel grids as sparse FloatGrids, one per entry (in list order; OpenVDB
/// lists them by name when reading), each named as given (callers use "density", "erosion",
/// "deposition", "material"). Voxel (i, j, k) of a grid becomes index coordinate (i, j, k)
/// under a linear transform of the grid's voxel size translated to its origin, so voxel centres
/// sit at geometry().position(i, j, k) in world space. Values with |v| <= 1e-6 are left
/// inactive (background 0); constant blocks become tiles. Grid class unknown (OpenVDB would
/// skip ZIP for a fog volume), ZIP + active-mask compression, deterministic.
/// @throws InputError if the list is empty, a name is empty or repeated, a grid pointer is null,
///         a grid is empty, its voxel size is not positive and finite, its origin not finite,
///         or a value is not finite (message names the grid and the bad value).
/// @throws IoError if the file cannot be written or the write is short (as writeHeightFieldVdb).
void writeDensityVdb(const std::string& path, const std::vector<std::pair<std::string, const Grid3<float>*>>& grids);

/// @brief Writes a dense vector grid as a Vec3SGrid named `gridName` (every voxel active, so
/// it reads back with the same box; values rounded to float), placed like writeDensityVdb.
/// @throws InputError if the name is empty, the grid empty, its voxel size not positive and
///         finite, its origin or a value not finite.
/// @throws IoError if the file cannot be written or the write is short (as writeHeightFieldVdb).
void writeVectorVdb(const std::string& path, const std::string& gridName, const Grid3<Vec3>& grid);

/// @brief Reads the Vec3SGrid or Vec3DGrid `gridName` of a VDB file into a dense grid covering
/// its active voxels' bounding box (inactive voxels inside it read the background). The
/// geometry's origin is the world position of the box's first voxel and voxelSize the
/// transform's scale; the transform must be an axis-aligned uniform scale plus translation.
/// Vector values are returned as stored (no change of space).
///
/// The file is checked before OpenVDB reads anything of it: it is read into memory and the
/// layout of the grid (header, grid descriptors, metadata sizes, transform, topology, leaf
/// buffers) is walked with every size checked against the bytes present and every ZIP chunk
/// inflated to the size expected; OpenVDB then reads the grid from those bytes. A truncated or
/// corrupt file is thus an IoError, never an allocation of what the file claims or a leak.
/// Supported: file format 222 to 224 (OpenVDB 3 and later) with grid offsets, ZIP, active-mask
/// or no compression (not Blosc), float/half storage, linear transforms, standard 5-4-3 trees.
/// @throws IoError if the file cannot be read, is truncated or corrupt, has no grid of that name,
///         the grid is not a vector grid, has no active voxel, holds a non-finite value, has
///         active voxels at index coordinates beyond +-2^30, or has a rotated, sheared or
///         non-uniform transform (messages name the path and the grid).
/// @throws InputError (field "gridName") if the active box spans more than 2^25 (33554432)
///         voxels, before the dense copy is allocated; the message gives the extent.
Grid3<Vec3> readVdbVectorGrid(const std::string& path, const std::string& gridName);

/// @brief Reads the FloatGrid or DoubleGrid `gridName` into a dense grid covering its active
/// voxels' bounding box, placed as readVdbVectorGrid does (e.g. to read back writeDensityVdb).
/// @throws IoError / InputError as readVdbVectorGrid (IoError if it is not a scalar grid).
Grid3<float> readVdbFloatGrid(const std::string& path, const std::string& gridName);

}  // namespace Atoll::io
