/// @file FieldSampler.cpp
/// @brief Bilinear reading of a sampled skeleton fitting function Γ and of its gradient.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "atoll/core/Error.h"
#include "atoll/ecosystem/SkeletonFitting.h"

namespace Atoll::ecosystem {
namespace {

// Cell (i, j) holding p (already clamped) and the position (t, u) in it, both in [0, 1].
struct CellPosition {
  int i, j;
  double t, u;
};

CellPosition locate(const GridGeometry& g, Vec2 p) {
  const double fx = (p.x - g.origin.x) / g.cellSize.x, fy = (p.y - g.origin.y) / g.cellSize.y;
  const int i = std::clamp(static_cast<int>(std::floor(fx)), 0, g.nx - 2);
  const int j = std::clamp(static_cast<int>(std::floor(fy)), 0, g.ny - 2);
  return {i, j, std::clamp(fx - i, 0.0, 1.0), std::clamp(fy - j, 0.0, 1.0)};
}

}  // namespace

FieldSampler::FieldSampler(Grid<double> field) : field_(std::move(field)) {
  const GridGeometry& g = field_.geometry();
  if (g.nx < 2 || g.ny < 2) throw InputError("field", "needs at least 2 x 2 samples");
  if (!(g.cellSize.x > 0.0) || !(g.cellSize.y > 0.0) || !std::isfinite(g.cellSize.x) || !std::isfinite(g.cellSize.y))
    throw InputError("field", "cell sizes must be positive and finite");
  if (!isFinite(g.origin)) throw InputError("field", "origin must be finite");
  if (field_.size() != g.count()) throw InputError("field", "sample count does not match its geometry");
  for (double v : field_.values()) {
    if (!std::isfinite(v)) throw InputError("field", "values must be finite, found " + valueText(v));
  }
  lower_ = g.origin;
  upper_ = g.position(g.nx - 1, g.ny - 1);
  gradient_ = Grid<Vec2>(g);
  tbb::parallel_for(tbb::blocked_range<int>(0, g.ny, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int j = rows.begin(); j != rows.end(); ++j) {
      for (int i = 0; i < g.nx; ++i) {
        const int i0 = std::max(i - 1, 0), i1 = std::min(i + 1, g.nx - 1);
        const int j0 = std::max(j - 1, 0), j1 = std::min(j + 1, g.ny - 1);
        gradient_(i, j) = {(field_(i1, j) - field_(i0, j)) / ((i1 - i0) * g.cellSize.x),
                           (field_(i, j1) - field_(i, j0)) / ((j1 - j0) * g.cellSize.y)};
      }
    }
  });
}

Vec2 FieldSampler::clamp(Vec2 p) const { return {std::clamp(p.x, lower_.x, upper_.x), std::clamp(p.y, lower_.y, upper_.y)}; }

double FieldSampler::cell() const { return std::min(field_.geometry().cellSize.x, field_.geometry().cellSize.y); }

double FieldSampler::value(Vec2 p) const {
  const CellPosition c = locate(field_.geometry(), clamp(p));
  const double a = field_(c.i, c.j) + (field_(c.i + 1, c.j) - field_(c.i, c.j)) * c.t;
  const double b = field_(c.i, c.j + 1) + (field_(c.i + 1, c.j + 1) - field_(c.i, c.j + 1)) * c.t;
  return a + (b - a) * c.u;
}

Vec2 FieldSampler::gradient(Vec2 p) const {
  const CellPosition c = locate(field_.geometry(), clamp(p));
  const Vec2 a = gradient_(c.i, c.j) + (gradient_(c.i + 1, c.j) - gradient_(c.i, c.j)) * c.t;
  const Vec2 b = gradient_(c.i, c.j + 1) + (gradient_(c.i + 1, c.j + 1) - gradient_(c.i, c.j + 1)) * c.t;
  return a + (b - a) * c.u;
}

}  // namespace Atoll::ecosystem
