#pragma once
/// @file StrokeFlow.h
/// @brief Flow strokes (a current under water, a wind in the air) and the velocity field they
/// draw: eq. 2.3 of the island chapter in 3D, rasterised once for thread-safe, allocation-free
/// velocity() calls.
#include <string>
#include <vector>

#include "atoll/core/Grid3.h"
#include "atoll/core/Vec2.h"
#include "atoll/core/Vec3.h"
#include "atoll/flow/FlowField.h"

namespace Atoll::flow {

/// @brief A flow stroke: a 3D polyline drawn in the direction of the flow (a current under water,
/// a wind in the air), splined by a centripetal Catmull-Rom curve.
struct FlowStroke {
  std::vector<Vec3> points;    ///< control points in drawing order [m]; at least two distinct
  double speed = 1.0;          ///< speed on the stroke [m/s] (negative reverses it)
  double sigma = 5.0;          ///< horizontal width of the Gaussian falloff [m], > 0
  double verticalSigma = 0.0;  ///< vertical width of the falloff [m]; 0: the same as sigma
};

/// @brief A grease-pencil stroke seen from the top, placed at `height` [m]: a FlowStroke whose
/// points are (x, y, height). Give it a verticalSigma for the thickness of the layer it moves.
FlowStroke planarStroke(const std::vector<Vec2>& points, double height, double speed, double sigma, double verticalSigma = 0.0);

/// @brief Eq. 2.3 in 3D: v(p) = sum over strokes C of speed_C T_C(p*) exp(-|p - p*|^2 / (2 sigma_C^2)),
/// with p* the point of C closest to p and T_C its unit tangent there. With a verticalSigma
/// sigma_z != sigma the distance is anisotropic: |p - p*|^2 / sigma^2 becomes
/// (dx^2 + dy^2) / sigma^2 + dz^2 / sigma_z^2 (p* is the closest point in that metric), so a 2D
/// stroke at a height moves a layer of thickness ~ sigma_z. The field is cut to zero beyond 4.5
/// widths (exp(-10) ~ 4e-5) and rasterised once on a regular grid over `region`; velocity()
/// interpolates it trilinearly there and evaluates eq. 2.3 directly (slowly) outside.
class StrokeFlow final : public FlowField {
 public:
  /// @param strokes the strokes (may be empty: no flow).
  /// @param region box to rasterise over [m] (min < max), e.g. the terrain's bounds.
  /// @param rasterSpacing grid spacing [m], horizontal and vertical; 0: a sixth of the narrowest
  /// sigma horizontally and of the narrowest sigma_z vertically (linear interpolation then errs
  /// by < 0.5% of the speed per axis), both coarsened so the raster stays under 2^21 nodes.
  /// @throws InputError naming the stroke and field for a bad stroke, region or spacing.
  StrokeFlow(const std::vector<FlowStroke>& strokes, const Box3& region, double rasterSpacing = 0.0);
  /// @brief Raster value inside the region, exact value outside [m/s].
  Vec3 velocity(const Vec3& p) const override;
  /// @brief Eq. 2.3 evaluated directly (slow; for tests and outside the region) [m/s].
  Vec3 exactVelocity(const Vec3& p) const;
  /// @brief Horizontal spacing of the raster actually used [m] (0 without strokes).
  double rasterSpacing() const { return spacing_; }
  /// @brief Vertical spacing of the raster actually used [m] (0 without strokes).
  double verticalRasterSpacing() const { return verticalSpacing_; }

 private:
  struct Curve {
    std::vector<Vec3> points;    // splined samples, z scaled by zScale [m]
    std::vector<Vec3> tangents;  // unit tangents at the samples, in world space
    double speed;
    double sigma;
    double zScale;  // sigma / sigma_z: z is scaled by it so the Gaussian becomes isotropic
  };
  // Checks one stroke (errors name `field`, e.g. "strokes[2]") and splines it in the scaled space.
  static Curve splineStroke(const FlowStroke& stroke, const std::string& field);
  // Eq. 2.3 at every node of raster_ (sized, zero), slab by slab.
  void rasterise();
  std::vector<Curve> curves_;
  Grid3<Vec3> raster_;  // node (i, j, k) at region.min + (i h, j h, k h_z)
  double spacing_ = 0.0, verticalSpacing_ = 0.0;
  Box3 region_;
};

}  // namespace Atoll::flow
