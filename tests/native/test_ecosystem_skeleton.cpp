// Plane geometry of skeletons, against hand-computed values.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "atoll/ecosystem/Skeleton.h"

namespace {

using Atoll::Vec2;
using Atoll::ecosystem::Skeleton;
using Atoll::ecosystem::SkeletonKind;

Skeleton square(double side) { return {SkeletonKind::Region, {{0, 0}, {side, 0}, {side, side}, {0, side}}}; }

Skeleton circle(Vec2 c, double r, int n) {
  Skeleton s{SkeletonKind::Region, {}};
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * std::numbers::pi * k / n;
    s.points.push_back({c.x + r * std::cos(a), c.y + r * std::sin(a)});
  }
  return s;
}

TEST(Skeleton, ClosestPointOfAPointIsItself) {
  const Skeleton s{SkeletonKind::Point, {{3, 4}}};
  const auto c = closestPoint(s, {0, 0});
  EXPECT_DOUBLE_EQ(c.distance, 5.0);
  EXPECT_EQ(c.point, (Vec2{3, 4}));
  EXPECT_EQ(c.segment, -1);
}

TEST(Skeleton, ClosestPointOnACurveIsTheFootOfThePerpendicular) {
  const Skeleton s{SkeletonKind::Curve, {{0, 0}, {10, 0}, {10, 10}}};
  auto c = closestPoint(s, {4, 3});
  EXPECT_DOUBLE_EQ(c.distance, 3.0);
  EXPECT_EQ(c.point, (Vec2{4, 0}));
  EXPECT_EQ(c.tangent, (Vec2{1, 0}));
  c = closestPoint(s, {13, 6});
  EXPECT_DOUBLE_EQ(c.distance, 3.0);
  EXPECT_EQ(c.segment, 1);
  c = closestPoint(s, {-3, -4});  // beyond the first end: the end itself
  EXPECT_DOUBLE_EQ(c.distance, 5.0);
}

TEST(Skeleton, ARegionsOutlineIncludesItsClosingSide) {
  const auto c = closestPoint(square(10), {-2, 5});
  EXPECT_DOUBLE_EQ(c.distance, 2.0);
  EXPECT_EQ(c.segment, 3);
}

TEST(Skeleton, InsideTestsMatchASquareAndAConcavePolygon) {
  EXPECT_TRUE(contains(square(10), {5, 5}));
  EXPECT_FALSE(contains(square(10), {15, 5}));
  const Skeleton u{SkeletonKind::Region, {{0, 0}, {9, 0}, {9, 9}, {6, 9}, {6, 3}, {3, 3}, {3, 9}, {0, 9}}};  // a U
  EXPECT_TRUE(contains(u, {1.5, 6}));
  EXPECT_FALSE(contains(u, {4.5, 6}));  // in the notch
  EXPECT_FALSE(contains(Skeleton{SkeletonKind::Curve, {{0, 0}, {1, 1}}}, {0.5, 0.5}));
}

TEST(Skeleton, LengthAreaAndCentreOfKnownShapes) {
  EXPECT_DOUBLE_EQ(length(square(10)), 40.0);
  EXPECT_DOUBLE_EQ(area(square(10)), 100.0);
  const Skeleton cw{SkeletonKind::Region, {{0, 0}, {0, 10}, {10, 10}, {10, 0}}};
  EXPECT_DOUBLE_EQ(area(cw), 100.0);
  EXPECT_DOUBLE_EQ(Atoll::ecosystem::signedArea(cw.points), -100.0);
  const Skeleton disc = circle({5, -2}, 20, 256);
  EXPECT_NEAR(area(disc), std::numbers::pi * 400.0, 0.001 * std::numbers::pi * 400.0);
  const Vec2 c = centre(disc);
  EXPECT_NEAR(c.x, 5.0, 1e-9);
  EXPECT_NEAR(c.y, -2.0, 1e-9);
  const Skeleton bent{SkeletonKind::Curve, {{0, 0}, {10, 0}, {10, 10}}};
  EXPECT_EQ(centre(bent), (Vec2{10, 0}));
  EXPECT_DOUBLE_EQ(area(bent), 0.0);
}

TEST(Skeleton, SelfIntersectionsAreFoundAndNeighboursAreNot) {
  EXPECT_FALSE(selfIntersects(square(10)));
  const Skeleton bowtie{SkeletonKind::Region, {{0, 0}, {10, 10}, {10, 0}, {0, 10}}};
  EXPECT_TRUE(selfIntersects(bowtie));
  const Skeleton loop{SkeletonKind::Curve, {{0, 0}, {10, 0}, {10, 10}, {5, -5}}};
  EXPECT_TRUE(selfIntersects(loop));
  const Skeleton zigzag{SkeletonKind::Curve, {{0, 0}, {10, 0}, {0, 1}, {10, 2}}};
  EXPECT_FALSE(selfIntersects(zigzag));
  const Skeleton touching{SkeletonKind::Curve, {{0, 0}, {10, 0}, {10, 5}, {5, 0}}};  // ends on the first segment
  EXPECT_TRUE(selfIntersects(touching));
}

TEST(Skeleton, WellFormedNeedsEnoughFiniteDistinctPoints) {
  EXPECT_TRUE(isWellFormed(square(1)));
  EXPECT_FALSE(isWellFormed(Skeleton{SkeletonKind::Region, {{0, 0}, {1, 0}}}));
  EXPECT_FALSE(isWellFormed(Skeleton{SkeletonKind::Curve, {{0, 0}, {0, 0}}}));
  EXPECT_FALSE(isWellFormed(Skeleton{SkeletonKind::Point, {{0, 0}, {1, 0}}}));
  EXPECT_FALSE(isWellFormed(Skeleton{SkeletonKind::Point, {{NAN, 0}}}));
  EXPECT_FALSE(isWellFormed(Skeleton{SkeletonKind::Region, {{0, 0}, {1, 0}, {1, 1}, {0, 0}}}));  // closing side of length 0
}

}  // namespace
