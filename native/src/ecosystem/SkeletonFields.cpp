/// @file SkeletonFields.cpp
/// @brief Distance, direction and inside fields of the skeletons of one object type, and the
/// Gaussian deposition weights of one object, on the environment's grid.
#include "atoll/ecosystem/SkeletonFields.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>

#include "atoll/core/Error.h"

namespace Atoll::ecosystem {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void checkGeometry(const GridGeometry& g) {
  if (g.nx < 1) throw InputError("grid.nx", "must be at least 1, got " + std::to_string(g.nx));
  if (g.ny < 1) throw InputError("grid.ny", "must be at least 1, got " + std::to_string(g.ny));
  if (!isFinite(g.cellSize) || !(g.cellSize.x > 0.0) || !(g.cellSize.y > 0.0))
    throw InputError("grid.cellSize",
                     "must be finite and > 0, got (" + valueText(g.cellSize.x) + ", " + valueText(g.cellSize.y) + ")");
  if (!isFinite(g.origin))
    throw InputError("grid.origin", "must be finite, got (" + valueText(g.origin.x) + ", " + valueText(g.origin.y) + ")");
}

/// One segment of a curve or an outline, or a point skeleton as a segment of length 0.
struct Segment {
  Vec2 a;
  Vec2 ab;  ///< end − start [m]; zero for a point
  double l2 = 0.0;
};

/// Squared distance from p to the segment and its closest point, with closestPoint()'s arithmetic.
inline double distance2(const Segment& s, Vec2 p, Vec2& closest) {
  const double t = s.l2 > 0.0 ? std::clamp(dot(p - s.a, s.ab) / s.l2, 0.0, 1.0) : 0.0;
  closest = s.a + s.ab * t;
  return length2(p - closest);
}

void appendSegments(const Skeleton& s, std::vector<Segment>& out) {
  const std::size_t n = s.points.size();
  if (s.kind == SkeletonKind::Point) {
    out.push_back({s.points.front(), Vec2{}, 0.0});
    return;
  }
  const std::size_t count = s.kind == SkeletonKind::Region ? n : n - 1;
  for (std::size_t k = 0; k < count; ++k) {
    const Vec2 a = s.points[k], ab = s.points[(k + 1) % n] - a;
    out.push_back({a, ab, length2(ab)});
  }
}

/// Crossings of the outline of region `s` with the horizontal line at height y, computed as
/// contains() does, sorted: a sample at x is inside when an odd number of them lie beyond x.
void rowCrossings(const Skeleton& s, double y, std::vector<double>& xs) {
  xs.clear();
  const std::size_t n = s.points.size();
  for (std::size_t k = 0, prev = n - 1; k < n; prev = k++) {
    const Vec2 a = s.points[k], b = s.points[prev];
    if ((a.y > y) != (b.y > y)) xs.push_back((b.x - a.x) * (y - a.y) / (b.y - a.y) + a.x);
  }
  std::sort(xs.begin(), xs.end());
}

/// Marks with `mark` the samples i0..i1 (inclusive) of row j that lie inside region `s`.
template <class F>
void forInsideSamples(const Skeleton& s, const GridGeometry& g, int j, int i0, int i1, std::vector<double>& xs, F&& mark) {
  const double y = g.position(0, j).y;
  rowCrossings(s, y, xs);
  if (xs.empty()) return;
  std::size_t beyondStart = 0;  // first crossing with x < crossing
  for (int i = i0; i <= i1; ++i) {
    const double x = g.position(i, j).x;
    while (beyondStart < xs.size() && !(x < xs[beyondStart])) ++beyondStart;
    if ((xs.size() - beyondStart) % 2 == 1) mark(i);
  }
}

void checkSkeleton(const Skeleton* s, const std::string& field) {
  if (s == nullptr) throw InputError(field, "is null");
  if (!isWellFormed(*s))
    throw InputError(field, "is not well formed (finite points, enough for its kind, no repeated consecutive point)");
}

/// A block of samples [i0, i1) × [j0, j1) and the segments that can be nearest to one of them.
struct Block {
  int i0, j0, i1, j1;
  std::size_t first, count;  ///< range in the flat candidate list
  double margin;             ///< floating-point allowance of the pruning bounds [m]
};

/// A segment that can be nearest to a sample of a block, and the square of a lower bound of its
/// distance from every sample of the block [m^2] (the distance between the block's box and the
/// segment's box, less the floating-point margin).
struct Candidate {
  Segment segment;  ///< a copy, for locality
  int index;        ///< the segment's index, for ties
  double lower2;
};

struct Box {
  Vec2 lo, hi;
};

constexpr int kLeafSamples = 8;  ///< blocks stop splitting at this many samples a side

/// Squared distance between two axis-aligned boxes (0 when they overlap).
inline double boxDistance2(const Box& a, const Box& b) {
  const double dx = std::max({0.0, b.lo.x - a.hi.x, a.lo.x - b.hi.x});
  const double dy = std::max({0.0, b.lo.y - a.hi.y, a.lo.y - b.hi.y});
  return dx * dx + dy * dy;
}

/// Squared distance from v to the farthest corner of box b.
inline double farthest2(const Box& b, Vec2 v) {
  const double fx = std::max(std::abs(v.x - b.lo.x), std::abs(v.x - b.hi.x));
  const double fy = std::max(std::abs(v.y - b.lo.y), std::abs(v.y - b.hi.y));
  return fx * fx + fy * fy;
}

/// A quadtree of sample blocks; each block keeps, from its parent's list, the segments that can be
/// nearest to one of its samples: those whose box is no farther from the block's box than the
/// smallest upper bound U (over the segments) of the distance from the block's samples to a
/// segment, U <= the distance from the block's farthest corner to one of the segment's ends.
class BlockTree {
 public:
  BlockTree(const GridGeometry& g, const std::vector<Segment>& segments) : g_(g), segments_(segments) {
    boxes_.reserve(segments.size());
    for (const Segment& s : segments) {
      const Vec2 b = s.a + s.ab;
      boxes_.push_back({{std::min(s.a.x, b.x), std::min(s.a.y, b.y)}, {std::max(s.a.x, b.x), std::max(s.a.y, b.y)}});
    }
  }

  void build(const std::vector<int>& all) { refine(0, 0, g_.nx, g_.ny, all); }
  const std::vector<Block>& leaves() const { return leaves_; }
  const std::vector<Candidate>& candidates() const { return candidates_; }

 private:
  void refine(int i0, int j0, int i1, int j1, const std::vector<int>& parent) {
    const Box node{g_.position(i0, j0), g_.position(i1 - 1, j1 - 1)};
    double upper2 = kInf;
    lower2_.resize(parent.size());
    for (std::size_t k = 0; k < parent.size(); ++k) {
      const Segment& s = segments_[parent[k]];
      upper2 = std::min({upper2, farthest2(node, s.a), farthest2(node, s.a + s.ab)});
      lower2_[k] = boxDistance2(node, boxes_[parent[k]]);
    }
    const double upper = std::sqrt(upper2);
    const double margin =
        1e-9 * (1.0 + upper + std::abs(node.lo.x) + std::abs(node.lo.y) + std::abs(node.hi.x) + std::abs(node.hi.y));
    const double keep2 = (upper + margin) * (upper + margin);
    std::vector<int> kept;
    kept.reserve(parent.size());
    for (std::size_t k = 0; k < parent.size(); ++k) {
      if (lower2_[k] <= keep2) kept.push_back(parent[k]);
    }
    const bool small = i1 - i0 <= kLeafSamples && j1 - j0 <= kLeafSamples;
    if (small || kept.size() <= 1) {
      // Nearest boxes first, so that the search at a sample can stop early.
      const std::size_t first = candidates_.size();
      for (int s : kept) {
        const double lower = std::max(0.0, std::sqrt(boxDistance2(node, boxes_[s])) - margin);
        candidates_.push_back({segments_[s], s, lower * lower});
      }
      std::stable_sort(candidates_.begin() + static_cast<std::ptrdiff_t>(first), candidates_.end(),
                       [](const Candidate& a, const Candidate& b) { return a.lower2 < b.lower2; });
      leaves_.push_back({i0, j0, i1, j1, first, kept.size(), margin});
      return;
    }
    const int im = i1 - i0 > kLeafSamples ? (i0 + i1) / 2 : i1;
    const int jm = j1 - j0 > kLeafSamples ? (j0 + j1) / 2 : j1;
    refine(i0, j0, im, jm, kept);
    if (im < i1) refine(im, j0, i1, jm, kept);
    if (jm < j1) refine(i0, jm, im, j1, kept);
    if (im < i1 && jm < j1) refine(im, jm, i1, j1, kept);
  }

  const GridGeometry& g_;
  const std::vector<Segment>& segments_;
  std::vector<Box> boxes_;
  std::vector<Block> leaves_;
  std::vector<Candidate> candidates_;
  std::vector<double> lower2_;  // scratch
};

}  // namespace

double noObjectDistance(const GridGeometry& geometry) {
  return 10.0 * length(Vec2{geometry.nx * geometry.cellSize.x, geometry.ny * geometry.cellSize.y});
}

SkeletonField skeletonField(const GridGeometry& geometry, const std::vector<const Skeleton*>& skeletons) {
  checkGeometry(geometry);
  for (std::size_t k = 0; k < skeletons.size(); ++k) checkSkeleton(skeletons[k], "skeletons[" + std::to_string(k) + "]");

  SkeletonField field{Grid<double>(geometry, noObjectDistance(geometry)), Grid<Vec2>(geometry), Grid<double>(geometry, 0.0)};
  if (skeletons.empty()) return field;

  std::vector<Segment> segments;
  std::vector<const Skeleton*> regions;
  for (const Skeleton* s : skeletons) {
    appendSegments(*s, segments);
    if (s->kind == SkeletonKind::Region) regions.push_back(s);
  }

  // inside_T, row by row, with the even-odd arithmetic of contains().
  if (!regions.empty()) {
    tbb::parallel_for(tbb::blocked_range<int>(0, geometry.ny), [&](const tbb::blocked_range<int>& rows) {
      std::vector<double> xs;
      for (int j = rows.begin(); j < rows.end(); ++j) {
        for (const Skeleton* r : regions) {
          forInsideSamples(*r, geometry, j, 0, geometry.nx - 1, xs, [&](int i) { field.inside(i, j) = 1.0; });
        }
      }
    });
  }

  std::vector<int> all(segments.size());
  for (std::size_t k = 0; k < segments.size(); ++k) all[k] = static_cast<int>(k);
  BlockTree tree(geometry, segments);
  tree.build(all);
  const std::vector<Block>& leaves = tree.leaves();
  const std::vector<Candidate>& candidates = tree.candidates();

  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves.size()), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t b = range.begin(); b < range.end(); ++b) {
      const Block& block = leaves[b];
      for (int j = block.j0; j < block.j1; ++j) {
        for (int i = block.i0; i < block.i1; ++i) {
          if (field.inside(i, j) != 0.0) {
            field.distance(i, j) = 0.0;
            continue;
          }
          // The candidates come by increasing lower bound; once that bound exceeds the best
          // distance so far (with the margin), no later candidate can be nearer. Ties go to the
          // lowest segment index, as in a brute-force scan.
          const Vec2 p = geometry.position(i, j);
          double best = kInf;
          int bestSegment = -1;
          Vec2 nearest;
          for (std::size_t c = block.first; c < block.first + block.count; ++c) {
            const Candidate& cand = candidates[c];
            if (cand.lower2 > best) break;
            Vec2 q;
            const double d2 = distance2(cand.segment, p, q);
            if (d2 < best || (d2 == best && cand.index < bestSegment)) {
              best = d2;
              bestSegment = cand.index;
              nearest = q;
            }
          }
          const double d = std::sqrt(best);
          field.distance(i, j) = d;
          field.direction(i, j) = d > 0.0 ? (nearest - p) * (1.0 / d) : Vec2{};
        }
      }
    }
  });
  return field;
}

void markNear(std::vector<char>& mask, const GridGeometry& g, const Skeleton& skeleton, double reach) {
  checkGeometry(g);
  checkSkeleton(&skeleton, "skeleton");
  if (!std::isfinite(reach) || !(reach > 0.0)) throw InputError("reach", "must be finite and > 0, got " + valueText(reach));
  if (mask.size() != g.count()) throw InputError("mask", "must have one entry per sample of the grid");
  // Sample index ranges one wider than [v − reach, v + reach] (the test at each sample decides).
  auto range = [](double lo, double hi, double origin, double cell, int n, int& first, int& last) {
    first = static_cast<int>(std::clamp(std::floor((lo - origin) / cell) - 1.0, 0.0, static_cast<double>(n - 1)));
    last = static_cast<int>(std::clamp(std::ceil((hi - origin) / cell) + 1.0, 0.0, static_cast<double>(n - 1)));
  };
  std::vector<Segment> segments;
  appendSegments(skeleton, segments);
  for (const Segment& s : segments) {
    const Vec2 a = s.a, b = s.a + s.ab;
    int i0, i1, j0, j1;
    range(std::min(a.x, b.x) - reach, std::max(a.x, b.x) + reach, g.origin.x, g.cellSize.x, g.nx, i0, i1);
    range(std::min(a.y, b.y) - reach, std::max(a.y, b.y) + reach, g.origin.y, g.cellSize.y, g.ny, j0, j1);
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        Vec2 q;
        // skeletonField's distance is the square root of the smallest squared distance, and the
        // square root is monotone: below `reach` there exactly when it is for one segment.
        if (std::sqrt(distance2(s, g.position(i, j), q)) < reach) mask[static_cast<std::size_t>(j) * g.nx + i] = 1;
      }
    }
  }
  if (skeleton.kind == SkeletonKind::Region) {
    double lo = kInf, hi = -kInf;
    for (const Vec2& v : skeleton.points) lo = std::min(lo, v.y), hi = std::max(hi, v.y);
    int j0, j1;
    range(lo, hi, g.origin.y, g.cellSize.y, g.ny, j0, j1);
    std::vector<double> xs;
    for (int j = j0; j <= j1; ++j)
      forInsideSamples(skeleton, g, j, 0, g.nx - 1, xs, [&](int i) { mask[static_cast<std::size_t>(j) * g.nx + i] = 1; });
  }
}

double addDepositionWeights(Grid<double>& weights, const Skeleton& skeleton, double sigma, double amount) {
  const GridGeometry& g = weights.geometry();
  checkGeometry(g);
  checkSkeleton(&skeleton, "skeleton");
  if (!std::isfinite(sigma) || !(sigma > 0.0)) throw InputError("sigma", "must be finite and > 0, got " + valueText(sigma));
  if (!std::isfinite(amount)) throw InputError("amount", "must be finite, got " + valueText(amount));

  const double reach = std::max(4.0 * sigma, length(g.cellSize));
  // Samples within the skeleton's box grown by the reach.
  Vec2 lo{kInf, kInf}, hi{-kInf, -kInf};
  for (const Vec2& v : skeleton.points) {
    lo = {std::min(lo.x, v.x), std::min(lo.y, v.y)};
    hi = {std::max(hi.x, v.x), std::max(hi.y, v.y)};
  }
  auto firstIndex = [](double v, double origin, double cell, int n) {
    return static_cast<int>(std::clamp(std::ceil((v - origin) / cell), 0.0, static_cast<double>(n)));
  };
  auto lastIndex = [](double v, double origin, double cell, int n) {
    return static_cast<int>(std::clamp(std::floor((v - origin) / cell), -1.0, static_cast<double>(n - 1)));
  };
  const int i0 = firstIndex(lo.x - reach, g.origin.x, g.cellSize.x, g.nx);
  const int i1 = lastIndex(hi.x + reach, g.origin.x, g.cellSize.x, g.nx);
  const int j0 = firstIndex(lo.y - reach, g.origin.y, g.cellSize.y, g.ny);
  const int j1 = lastIndex(hi.y + reach, g.origin.y, g.cellSize.y, g.ny);
  if (i1 < i0 || j1 < j0) return 0.0;
  const int w = i1 - i0 + 1, h = j1 - j0 + 1;
  std::vector<double> d2(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), kInf);
  auto at = [&](int i, int j) -> double& {
    return d2[static_cast<std::size_t>(j - j0) * static_cast<std::size_t>(w) + static_cast<std::size_t>(i - i0)];
  };

  // Each segment only updates the samples within its own box grown by the reach.
  std::vector<Segment> segments;
  appendSegments(skeleton, segments);
  for (const Segment& s : segments) {
    const Vec2 a = s.a, b = s.a + s.ab;
    const int si0 = std::max(i0, firstIndex(std::min(a.x, b.x) - reach, g.origin.x, g.cellSize.x, g.nx));
    const int si1 = std::min(i1, lastIndex(std::max(a.x, b.x) + reach, g.origin.x, g.cellSize.x, g.nx));
    const int sj0 = std::max(j0, firstIndex(std::min(a.y, b.y) - reach, g.origin.y, g.cellSize.y, g.ny));
    const int sj1 = std::min(j1, lastIndex(std::max(a.y, b.y) + reach, g.origin.y, g.cellSize.y, g.ny));
    for (int j = sj0; j <= sj1; ++j) {
      for (int i = si0; i <= si1; ++i) {
        Vec2 q;
        double& cell = at(i, j);
        cell = std::min(cell, distance2(s, g.position(i, j), q));
      }
    }
  }
  if (skeleton.kind == SkeletonKind::Region) {
    std::vector<double> xs;
    for (int j = j0; j <= j1; ++j) forInsideSamples(skeleton, g, j, i0, i1, xs, [&](int i) { at(i, j) = 0.0; });
  }

  // exp(-(d² − d²min) / 2σ²) is the kernel up to a constant factor that the normalisation removes;
  // it keeps the nearest sample at weight 1 however small sigma is.
  const double reach2 = reach * reach;
  double nearest2 = kInf;
  for (double v : d2) nearest2 = std::min(nearest2, v);
  if (!(nearest2 <= reach2)) return 0.0;
  const double inv2s2 = 1.0 / (2.0 * sigma * sigma);
  double total = 0.0;
  for (double& v : d2) {
    v = v <= reach2 ? std::exp(-(v - nearest2) * inv2s2) : 0.0;
    total += v;
  }
  const double scale = amount / (total * g.cellSize.x * g.cellSize.y);
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) weights(i, j) += at(i, j) * scale;
  }
  return amount;
}

}  // namespace Atoll::ecosystem
