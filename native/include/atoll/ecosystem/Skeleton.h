#pragma once
/// @file Skeleton.h
/// @brief The skeleton of an environmental object (thesis §3.3.2, §3.4.2): a point (a coral
/// colony, a rock), an open curve (a reef, a river, a canyon) or a closed region (a lagoon's sand,
/// a beach), in world XY [m], and the plane geometry every part of the ecosystem measures on it.
#include <optional>
#include <vector>

#include "atoll/core/Vec2.h"

namespace Atoll::ecosystem {

/// @brief What kind of skeleton an object type has.
enum class SkeletonKind { Point, Curve, Region };

/// @brief A skeleton in world XY [m]. Point: one position. Curve: an open polyline of at least 2
/// points. Region: a closed polygon of at least 3 points (the last point is not repeated), either
/// orientation.
struct Skeleton {
  SkeletonKind kind = SkeletonKind::Point;
  std::vector<Vec2> points;
};

/// @brief The closest point of a skeleton to `p` (of its polyline or polygon outline; a point's
/// own position), the distance to it [m] and, for curves and outlines, the unit tangent of the
/// segment it lies on (zero for a point).
struct ClosestPoint {
  Vec2 point;
  double distance = 0.0;
  Vec2 tangent;
  int segment = -1;  ///< index of the segment's first point; -1 for a point skeleton
};

/// @brief The closest point of `s` to `p`. For a region this is on its outline (use contains()
/// for the inside). @pre s has the points its kind needs (see isWellFormed()).
ClosestPoint closestPoint(const Skeleton& s, Vec2 p);

/// @brief True when `p` lies inside region `s` (even-odd rule; false for points and curves).
bool contains(const Skeleton& s, Vec2 p);

/// @brief Length of a curve, perimeter of a region, 0 for a point [m].
double length(const Skeleton& s);

/// @brief Area enclosed by a region (absolute value of the shoelace formula), 0 otherwise [m^2].
double area(const Skeleton& s);

/// @brief Signed area of a closed polygon: positive when counter-clockwise [m^2].
double signedArea(const std::vector<Vec2>& polygon);

/// @brief True when two non-adjacent segments of the curve or outline cross or touch (the
/// closing segment of a region included).
bool selfIntersects(const Skeleton& s);

/// @brief True when the skeleton has finite points, as many as its kind needs, and (curves,
/// regions) no two consecutive points at the same place.
bool isWellFormed(const Skeleton& s);

/// @brief Centre of the skeleton: the point, the curve's middle by length, the region's centroid.
Vec2 centre(const Skeleton& s);

}  // namespace Atoll::ecosystem
