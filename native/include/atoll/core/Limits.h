#pragma once
/// @file Limits.h
/// @brief The documented limits of every input (docs/robustness.md): the world's extent, the
/// sizes of grids, strokes, runs and documents, and the memory a run may ask for. Every number
/// that enters the engine is checked against them before any work, so that no input can crash,
/// hang or exhaust the process it runs in (an artist's Blender).
#include <cstddef>
#include <string>

#include "atoll/core/Vec2.h"
#include "atoll/core/Vec3.h"

namespace Atoll::limits {

/// @brief Largest |coordinate| of any position (points, centres, sources) [m]: 10 000 km.
inline constexpr double kWorldExtent = 1e7;
/// @brief Largest length (sizes, widths, radii, cell sizes, strengths) [m]: 20 000 km.
inline constexpr double kMaxLength = 2e7;
/// @brief Samples per side of an island grid or of a terrain grid.
inline constexpr int kMaxGridSide = 8192;
/// @brief Samples of one 2D grid in all (8192²).
inline constexpr double kMaxGridSamples = 67108864.0;
/// @brief Control points of one stroke (ring, profile, wind or flow stroke).
inline constexpr std::size_t kMaxStrokePoints = 100000;
/// @brief Samples of one curve resampled by arc length (its length over its sample spacing).
inline constexpr double kMaxCurveSamples = 1e6;
/// @brief Nesting depth of a JSON document (objects and arrays).
inline constexpr int kMaxJsonDepth = 64;
/// @brief Size of a JSON document [bytes]: 64 MiB.
inline constexpr std::size_t kMaxDocumentBytes = std::size_t(64) << 20;
/// @brief Erosion particles per iteration.
inline constexpr int kMaxParticlesPerIteration = 1000000;
/// @brief Erosion iterations.
inline constexpr int kMaxIterations = 10000;
/// @brief Erosion particles in one run (particles per iteration × iterations).
inline constexpr double kMaxParticles = 1e7;
/// @brief Verlet steps of one particle, and its ground contacts.
inline constexpr int kMaxParticleSteps = 100000;
/// @brief Voxels of a voxel terrain or of a sampled volume (2^27).
inline constexpr double kMaxVoxels = 134217728.0;
/// @brief Stable Fluids: cells per side, cells in all (2^22), and steps.
inline constexpr int kMaxFluidCellsPerSide = 256;
inline constexpr double kMaxFluidCells = 4194304.0;
inline constexpr int kMaxFluidSteps = 10000;
/// @brief Triangles of a mesh terrain (2^22).
inline constexpr double kMaxMeshTriangles = 4194304.0;
/// @brief Terrain cells (or voxels) an erosion run may change at most: every particle using all
/// its ground contacts, each changing the cells of its ball (about 100 s on two cores).
inline constexpr double kMaxContactWork = 1e11;
/// @brief Share of the machine's physical memory one run may plan to use.
inline constexpr double kMemoryShare = 0.5;

/// @brief Physical memory of this machine [bytes] (sysconf); 8 GiB if it cannot be read.
double physicalMemoryBytes();

/// @brief Throws InputError(field) unless v is finite and |v| <= kWorldExtent.
void requireCoordinate(double v, const std::string& field);
/// @brief requireCoordinate on both components, naming them field[0], field[1].
void requirePoint(Vec2 p, const std::string& field);
/// @brief requireCoordinate on the three components, naming them field[0..2].
void requirePoint(const Vec3& p, const std::string& field);
/// @brief Throws InputError(field) unless v is finite and in (0, kMaxLength] (or [0, kMaxLength]
/// when `zeroAllowed`).
void requireLength(double v, const std::string& field, bool zeroAllowed = false);
/// @brief Throws InputError(field) unless v is finite and in [lo, hi].
void requireRange(double v, double lo, double hi, const std::string& field);
/// @brief Throws InputError(field) unless a stroke's point count is at most kMaxStrokePoints.
void requireStrokeSize(std::size_t points, const std::string& field);
/// @brief Throws InputError(field) naming the estimate when `bytes` exceeds kMemoryShare of
/// the machine's memory; `what` says what would need it ("an island of 8192 x 8192 samples").
void requireMemory(double bytes, const std::string& field, const std::string& what);

/// @brief floor(x) as an index clamped to [lo, hi]; NaN gives lo. Never converts an
/// out-of-range double to int.
int clampedFloor(double x, int lo, int hi);
/// @brief ceil(x) as an index clamped to [lo, hi]; NaN gives lo.
int clampedCeil(double x, int lo, int hi);

}  // namespace Atoll::limits
