#pragma once
/// @file WindField.h
/// @brief Wind deformation Phi (eq. 2.3) from user strokes, and its inverse warp (eq. 2.4).
#include <functional>
#include <vector>

#include "atoll/core/CatmullRom.h"
#include "atoll/core/Grid.h"
#include "atoll/island/IslandSketch.h"

namespace Atoll::island {

/// @brief Phi(p) = sum over strokes C of strength_C * T_C(p*) * exp(-|p - p*|^2 / (2 sigma_C^2)),
/// with p* the closest point of C to p and T_C the unit tangent there.
/// The thesis writes C'(q); we use the arc-length tangent scaled by a strength in metres so the
/// displacement does not depend on how fast or densely the stroke was drawn (docs/island.md).
class WindField {
 public:
  WindField() = default;
  /// @brief Splines the strokes and rasterises Phi over `extent` (plus a margin) at a spacing
  /// fine enough for the narrowest stroke (sigma / 6), never finer than the output grid needs.
  WindField(const std::vector<WindStroke>& strokes, const GridGeometry& extent);

  bool empty() const { return curves_.empty(); }
  /// @brief Multiplies the rasterised field by factor(p) at every raster node; used to bake the
  /// resistance of eq. 2.5, (1 - rho(x~(p))), into the field once instead of per sample.
  void scale(const std::function<double(Vec2)>& factor);
  /// @brief Phi at p, interpolated from the raster [m].
  Vec2 displacement(Vec2 p) const;
  /// @brief Phi at p evaluated directly from eq. 2.3 (slow; for tests and checks) [m].
  Vec2 exactDisplacement(Vec2 p) const;
  /// @brief Raster spacing actually used [m].
  Vec2 rasterSpacing() const { return raster_.geometry().cellSize; }

 private:
  struct Curve {
    SampledCurve samples;
    double sigma;
    double strength;
  };
  std::vector<Curve> curves_;
  Grid<Vec2> raster_;
};

}  // namespace Atoll::island
