#pragma once
/// @file SkeletonFields.h
/// @brief Fields that the skeletons of the environmental objects spread over the environment's
/// 2D grid (thesis §3.4.1, §3.5.1): for every object type T the variables distance_T,
/// direction_T and inside_T that fitness expressions read, and the Gaussian deposition weights
/// with which an object deposits and absorbs material around its skeleton.
///
/// Distance convention: the distance from a sample p to a point or curve skeleton is the
/// Euclidean distance to its closest point (closestPoint()); for a region it is 0 inside (even-odd
/// rule of contains()) and the distance to its outline outside. The distance to a set of
/// skeletons is the smallest of these.
///
/// Accuracy: skeletonField() is exact. It prunes with a quadtree of sample blocks, each keeping
/// only the segments that can be the nearest one for one of its samples (bounds with a
/// floating-point margin), and then evaluates the remaining segments at every sample with the
/// same arithmetic as closestPoint(), so it returns the brute-force minimum over all segments (to
/// rounding, ties going to the first skeleton and segment in order) at every sample.
#include <vector>

#include "atoll/core/Grid.h"
#include "atoll/core/Vec2.h"
#include "atoll/ecosystem/Skeleton.h"

namespace Atoll::ecosystem {

/// @brief Where the skeletons of the objects of one type lie, seen from every grid sample.
struct SkeletonField {
  /// Distance [m] from each sample to the nearest skeleton (0 inside a region). Without any
  /// skeleton it is noObjectDistance() everywhere.
  Grid<double> distance;
  /// Unit vector [1] from each sample towards its nearest skeleton point; zero where the distance
  /// is 0 (on a skeleton, inside a region) and where there is no skeleton.
  Grid<Vec2> direction;
  /// 1 at samples inside any region skeleton, else 0 [1].
  Grid<double> inside;
};

/// @brief The distance [m] reported when a type has no object at all: 10 times the diagonal of the
/// grid's extent (nx·cellSize.x, ny·cellSize.y), a finite value farther than any real skeleton
/// can be, so that expressions such as exp(-distance_T / 50) stay finite and evaluate to "far".
double noObjectDistance(const GridGeometry& geometry);

/// @brief distance_T, direction_T and inside_T of one object type on `geometry`.
/// @param skeletons the skeletons of all objects of the type (not owned; may be empty).
/// @throws InputError "grid.nx", "grid.ny" (< 1), "grid.cellSize" (not finite and > 0),
///   "grid.origin" (not finite), "skeletons[k]" (null or not isWellFormed()).
/// Work: a quadtree over blocks of 8×8 samples prunes the segments by box bounds, then each
/// sample tries its block's candidates nearest first and stops once none can be nearer (about 3
/// segment evaluations per sample with 50 objects on 256^2: ~2.4 ms per type on one core).
/// Parallel over blocks with tbb, identical results for any thread count.
SkeletonField skeletonField(const GridGeometry& geometry, const std::vector<const Skeleton*>& skeletons);

/// @brief Sets mask[k] to 1 at every sample k of `geometry` (row-major) whose distance to
/// `skeleton` is below `reach` [m] or that lies inside it (a region): where skeletonField() of a
/// set holding the skeleton would give distance < reach or inside > 0, to the bit. Only the
/// samples near the skeleton are visited, so the spacing of new objects from a type's objects
/// costs no distance field.
/// @throws InputError "grid.*" as skeletonField(), "skeleton" (not well formed), "reach" (not
///   finite and > 0), "mask" (not one entry per sample).
void markNear(std::vector<char>& mask, const GridGeometry& geometry, const Skeleton& skeleton, double reach);

/// @brief The Gaussian weights [1/m^2] with which one object deposits (or absorbs) material
/// (thesis §3.5.1, "the Gaussian kernel distance computation from the skeleton"), times `amount`,
/// added to `weights`.
///
/// weight(p) = exp(-d(p)^2 / (2 sigma^2)) / N with d(p) the distance from sample p to the
/// skeleton (0 inside a region, so a region deposits evenly over its inside and a Gaussian fringe
/// around its outline), and N chosen so that sum over samples of weight × cell area = 1. The kernel
/// is cut off beyond reach = max(4 sigma, cell diagonal) from the skeleton (the Gaussian's tail
/// there is < exp(-8) ≈ 3e-4 of its peak) and normalised over the samples it reaches, so the
/// whole `amount` lands on the grid even when part of the kernel falls off its edge; a sigma
/// smaller than the cell gives the nearest samples (the reach of one cell diagonal keeps at least
/// one sample for a skeleton over the grid). Only samples within the reach are visited.
/// @param weights the grid to add to; its geometry places the samples.
/// @param sigma the kernel's standard deviation [m], > 0.
/// @param amount the amount the weights integrate to [amount units]; negative absorbs.
/// @return the amount actually added: `amount`, or 0 when the skeleton lies farther than the reach
///   from every sample of the grid.
/// @throws InputError "grid.*" as skeletonField(), "skeleton" (not well formed), "sigma",
///   "amount" (not finite).
double addDepositionWeights(Grid<double>& weights, const Skeleton& skeleton, double sigma, double amount);

}  // namespace Atoll::ecosystem
