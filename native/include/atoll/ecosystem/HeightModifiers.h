#pragma once
/// @file HeightModifiers.h
/// @brief Height modifiers H⁺ of the environmental objects (thesis §3.5.2): each object has a
/// coarse height function H_o⁺ built on its skeleton (a mountain as a cone, a reef as a curved
/// cylinder, a coral boulder as a dome, a sand flat as a plateau), and the objects of the three
/// categories combine with the terrain's height by eq. 3.9.
///
/// Shape profile. With d the distance [m] from p to the skeleton (0 inside a region, see
/// SkeletonFields.h) and r the object's radius [m], every shape is a profile f(d) in [0, 1]:
///   Cone      f = max(0, 1 − d/r)                 (meant for points: a mountain, a volcano)
///   Dome      f = sqrt(max(0, 1 − (d/r)^2))       (points: a coral boulder, a half sphere)
///   Cylinder  f = sqrt(max(0, 1 − (d/r)^2))       (curves: a ridge of half-width r, a reef)
///   Plateau   f = 1 for d = 0, 1 − (3t^2 − 2t^3) with t = d/r for 0 < d < r, 0 beyond
///             (regions: flat inside, falling smoothly, with zero slope at both ends, over a
///             margin r outside the outline)
///   None      f = 0                               (the object does not touch the height)
/// Any shape accepts any skeleton kind; the pairing above is the intended one. An object covers
/// p when f(p) > 0, i.e. when d < r (every sample inside its region).
///
/// Coarse height H_o⁺ of an object with amplitude a [m] at a point whose input height is H0:
///   G (Ground, "from an absolute zero of the terrain"): the object's top is at the absolute
///     altitude T = a; H_o⁺ = H0 + f · (T − H0).
///   A (Altitude, "the depth from the water surface"): the object's top is a metres below the
///     water level L, T = L − a (a < 0: above the water); H_o⁺ = H0 + f · (T − H0).
///   F (Surface, "bumps or carves"): H_o⁺ = a · f, a relief added to the ground (a < 0 carves).
/// So a G or A object reaches its altitude T on its skeleton and its flanks join the input
/// terrain at its rim (no step there); it can raise (T > H0) or lower (T < H0) the terrain.
///
/// Combination (eq. 3.9, H⁺ = max(H_G⁺, H_A⁺) + H_F⁺), at every sample p:
///   H_G⁺ = max of H_o⁺ over the G objects covering p,
///   H_A⁺ = min of H_o⁺ over the A objects covering p,
///   H_F⁺ = sum of H_o⁺ over the F objects (0 where none covers),
///   H(p) = max(H_G⁺, H_A⁺) + H_F⁺ where some G or A object covers p (a category none of whose
///          objects covers p drops out of the max),
///   H(p) = H0(p) + H_F⁺ where no G or A object covers p: the terrain keeps its input height.
/// G objects build up (the highest wins where they overlap), A objects follow depth (the deepest
/// target wins, e.g. a lagoon's floor dug into a reef flat), and where both cover a point the
/// higher of the two wins.
#include <utility>
#include <vector>

#include "atoll/core/Grid.h"
#include "atoll/core/Vec2.h"
#include "atoll/ecosystem/Skeleton.h"

namespace Atoll::ecosystem {

/// @brief The reference of an object's coarse height (thesis §3.5.2: G, A, F).
enum class HeightCategory {
  Ground,    ///< G: top at an absolute altitude [m]
  Altitude,  ///< A: top at a depth below the water level [m]
  Surface    ///< F: a bump or a carve added to the ground [m]
};

/// @brief The shape of an object's coarse height function around its skeleton.
enum class CoarseShape { None, Cone, Dome, Cylinder, Plateau };

/// @brief How one object modifies the height of the terrain.
struct CoarseHeight {
  CoarseShape shape = CoarseShape::None;
  HeightCategory category = HeightCategory::Surface;
  /// G: altitude of the top [m]; A: depth of the top below the water level [m]; F: height of the
  /// bump [m] (negative: depth of the carve).
  double amplitude = 0.0;
  /// Reach of the shape from the skeleton [m], > 0 (a cone's base radius, a ridge's half-width, a
  /// plateau's margin). Ignored for CoarseShape::None.
  double radius = 1.0;
};

/// @brief The profile f in [0, 1] of `shape` at distance d >= 0 [m] from the skeleton, radius r [m].
double shapeProfile(CoarseShape shape, double d, double r);

/// @brief The coarse height H_o⁺(p) [m] of one object (see the file comment) and whether it covers p.
/// @param waterLevel the water level L [m] (used by A objects).
/// @param baseHeight the input height H0(p) [m] (used by G and A objects).
/// @param covers when not null, set to whether f(p) > 0.
/// @throws InputError "radius", "amplitude", "waterLevel", "baseHeight" (not finite, radius <= 0),
///   "skeleton" (not well formed).
double coarseHeight(const CoarseHeight& object, const Skeleton& skeleton, Vec2 p, double waterLevel, double baseHeight,
                    bool* covers = nullptr);

/// @brief The terrain's heights H [m] after the height modifiers of `objects` (eq. 3.9 combined
/// with the input heights as the file comment states), on the geometry of `baseHeights`.
/// Only the samples within each object's reach (its skeleton's box grown by its radius) are
/// visited; rows are processed in parallel, each adding its objects in the given order, so the
/// result is identical for any thread count. Computed in double, stored as float.
/// @throws InputError "baseHeights.nx" / ".ny" / ".cellSize" / ".origin" (bad geometry),
///   "baseHeights(i, j)" (not finite), "waterLevel", "objects[k].skeleton" (null or not well
///   formed), "objects[k].radius", "objects[k].amplitude".
Grid<float> modifiedHeights(const Grid<float>& baseHeights, double waterLevel,
                            const std::vector<std::pair<const Skeleton*, CoarseHeight>>& objects);

}  // namespace Atoll::ecosystem
