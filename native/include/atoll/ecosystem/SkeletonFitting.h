#pragma once
/// @file SkeletonFitting.h
/// @brief Fitting the skeleton of a newly spawned environmental object to the environment
/// (thesis §3.4.2) with the skeleton fitting function Γ:
///  - a point climbs Γ to a local maximum (gradient ascent);
///  - a curve minimises the modified active-contour (snake) energy
///      E = E_internal + E_external + E_shape + E_gradient                      (3.1)-(3.4);
///  - a region minimises E = E_internal + E_external + E_shape with the Chan-Vese external
///    energy (inside and border, 3.5) and an area target (3.6); a move that makes its outline
///    cross itself is rejected (the thesis' infinite penalty).
///
/// Γ: a suitability, higher is better, for all three kinds. It is given as a field sampled on a
/// grid (evaluated by the caller from the object type's expression) and read by FieldSampler.
///
/// Sign conventions (the thesis minimises E_external = α_e ∫Γ for snakes but climbs Γ for points;
/// here all three kinds seek high Γ):
///  - point: climbs to a local maximum of Γ; its report's energy is −Γ(point);
///  - curve and region: E_external = −α_e ∫_C Γ ds (and −λ1 ∫_Ω Γ dA), so a curve settles on a
///    ridge of Γ and a region encloses high Γ. Γ = −|H − L| puts a coast on the water level.
///  - E_gradient (3.4; the thesis writes ΔΓ and means ∇Γ): E_gradient = −α_g ∫_C ⟨C'(s), ∇Γ⟩ ds
///    with C'(s) the unit tangent from the first point to the last. It is lowest when the curve,
///    walked from its first point to its last, climbs Γ: a river with Γ = −H runs downhill from its
///    source (first point) to its mouth (last point). For a field with an exact gradient this
///    term is −α_g (Γ(last) − Γ(first)), so it orients the curve without bending it; regions
///    have no such term (it is 0 on a closed outline).
///  - Adding a constant to Γ adds a pressure on the length (curve, border) or the area (inside);
///    E_shape holds the size.
///
/// Discretisation. A curve of n points has m = n − 1 segments, an outline of n points m = n. Its
/// parameter u runs over [0, 1] in m equal steps Δu = 1/m, and lengths are measured in units of
/// the reference length ℓ: the target length (curve) or the perimeter of the circle of the target
/// area, 2 √(π A) (region). With Pk the points [m]:
///  - E_internal = α_i ( Σ_segments |P(k+1) − Pk|² / (ℓ² Δu)
///                     + Σ_inner points |P(k+1) − 2 Pk + P(k−1)|² / (ℓ² Δu³) )
///    (∫|C'|² du + ∫|C''|² du of the curve scaled by 1/ℓ: 1 for evenly spaced points at the target
///    length, 4π² more for a circle; dimensionless). Both parts pull the curve shorter; keep α_i
///    small against α_s (the default biases a length by ~α_i/α_s, an area by ~20 α_i/α_s).
///  - E_external (curve) = −(α_e / ℓ) ∫_C Γ ds, the trapezoid rule on every segment cut into
///    pieces of about half a cell (the count is fixed for a fit from ℓ / m);
///  - E_external (region) = −(λ1 / A) ∫_Ω Γ dA − (λ2 / ℓ) ∫_C Γ ds, the inside integral by
///    Green's theorem, ∫_Ω Γ dA = ∮_C F dy with F(x, y) = ∫ Γ dx the exact x-antiderivative of the
///    bilinear Γ (so the inside integral is the one of the bilinear Γ, up to the trapezoid rule
///    along the outline; it is smooth in the points);
///  - E_gradient = −(α_g / ℓ) Σ_segments ⟨P(k+1) − Pk, ∇Γ⟩, ∇Γ by the midpoint rule on the pieces;
///  - E_shape (curve) = α_s ((L − T) / T)², L the polyline length, T the target length;
///    E_shape (region) = α_s ((|A_poly| − A) / A)², A_poly by the shoelace formula.
///  (Every term of the thesis divided by a power of ℓ, T or A so that the weights are
///  dimensionless apart from the scale of Γ: E_external compares with the others through the
///  change of Γ across the object, ℓ |∇Γ|.)
///
/// Descent. Explicit descent on the discrete energy: the gradient G by central differences
/// (1e-3 of a cell) of the exact discrete energy, smoothed along the skeleton into the direction
/// d = (I + μ K)⁻¹ G (K the path or cycle Laplacian of the points, μ = (n / 4)² for n points: a
/// Sobolev gradient, still a descent direction, that moves the curve as a whole instead of
/// point by point against the stiff curvature term), each move scaled so that the point
/// that moves most moves by the step τ (at most settings.step, and at most 0.3 times the shortest
/// segment, so no point jumps over a neighbouring segment), points clamped to the field's bounds.
/// A move is kept when it lowers the energy and, for a region, leaves the outline simple (a curve
/// may cross itself: a meandering river can loop); otherwise τ is halved
/// and the move tried again. After a kept move τ grows by 1.5 up to settings.step. The fit has
/// converged when τ falls below tolerance cells (no smaller move lowers the energy). The points
/// are resampled evenly by arc length (settings.samples of them; a curve keeps its ends) before
/// the first iteration, every 10 iterations and at the end, unless that would make an outline
/// cross itself. Deterministic; single-threaded; no state outside the call.
#include <functional>

#include "atoll/core/Grid.h"
#include "atoll/core/Vec2.h"
#include "atoll/ecosystem/Skeleton.h"

namespace Atoll::ecosystem {

/// @brief Reads a scalar field sampled on a grid (Γ [any unit]) at any point of the plane.
///
/// value(p): bilinear interpolation of the samples. gradient(p) [unit/m]: bilinear
/// interpolation of the central-difference gradients of the samples (one-sided on the border
/// rows and columns) — continuous, exact for linear fields, and zero at the maximum of a
/// quadratic field, unlike the gradient of the bilinear interpolant, which jumps at cell edges.
/// Points outside the grid are clamped to its border: the field is read at the nearest point of
/// its bounds. The sampler keeps its own copy of the field.
class FieldSampler {
 public:
  /// @brief @throws InputError("field") unless the field has at least 2 × 2 samples, positive
  /// finite cell sizes, a finite origin and finite values.
  explicit FieldSampler(Grid<double> field);

  /// @brief Γ at p (bilinear; p clamped to the bounds).
  double value(Vec2 p) const;
  /// @brief ∇Γ at p [unit/m] (bilinear interpolation of the central differences; p clamped).
  Vec2 gradient(Vec2 p) const;
  /// @brief p moved to the nearest point of the bounds [m].
  Vec2 clamp(Vec2 p) const;
  /// @brief Lowest corner of the bounds: the position of sample (0, 0) [m].
  Vec2 lower() const { return lower_; }
  /// @brief Highest corner of the bounds: the position of sample (nx − 1, ny − 1) [m].
  Vec2 upper() const { return upper_; }
  /// @brief The smaller of the two cell sizes [m]: the unit of steps and tolerances.
  double cell() const;
  /// @brief The samples.
  const Grid<double>& field() const { return field_; }

 private:
  Grid<double> field_;
  Grid<Vec2> gradient_;
  Vec2 lower_, upper_;
};

/// @brief How a skeleton is fitted. Weights are dimensionless (see the file comment), >= 0.
struct FitSettings {
  /// @brief Most descent (or ascent) iterations [1], >= 0. An iteration may try several steps.
  int iterations = 200;
  /// @brief Largest move of a point in one iteration [m], >= 0; 0: one cell (the smaller side).
  double step = 0.0;
  /// @brief Converged when the step falls below this share of a cell [1], > 0.
  double tolerance = 1e-3;
  /// @brief α_i: tension and curvature (3.1).
  double alphaInternal = 0.002;
  /// @brief α_e: the curve's external energy (3.2).
  double alphaExternal = 1.0;
  /// @brief α_s: the length (curve) or area (region) target (3.3, 3.6).
  double alphaShape = 10.0;
  /// @brief α_g: the curve's orientation along ∇Γ (3.4); 0: no orientation.
  double alphaGradient = 0.0;
  /// @brief λ1: the region's inside integral of Γ (3.5); 0: a region defined by its border.
  double lambdaInside = 1.0;
  /// @brief λ2: the region's border integral of Γ (3.5); 0: a region defined by its inside.
  double lambdaBorder = 1.0;
  /// @brief Points of a curve or an outline after resampling [1], 4 to 4096.
  int samples = 32;
  /// @brief Optional observer, called with the skeleton after every kept move and resampling
  /// (to follow or check a fit); empty: none.
  std::function<void(const Skeleton&)> onStep = {};
};

/// @brief What a fit did.
struct FitReport {
  int iterations = 0;         ///< iterations run [1]
  bool converged = false;     ///< the step fell below the tolerance before the iterations ran out
  double energy = 0.0;        ///< final energy: E of the curve or region, −Γ(point) for a point
  int rejectedCrossings = 0;  ///< lower-energy moves refused because the skeleton would cross itself
};

/// @brief Climbs Γ from `point` to a local maximum: steps of τ along ∇Γ / |∇Γ|, kept while Γ
/// still rises along the step at its end (⟨∇Γ(new), direction⟩ > 0), else τ halved; converged
/// when τ falls below the tolerance, ∇Γ vanishes or the bounds stop the point.
/// @param point the seed [m], replaced by the fitted position (clamped to the bounds).
/// @throws InputError naming "point" or "settings.*".
FitReport fitPoint(Vec2& point, const FieldSampler& gamma, const FitSettings& settings = {});

/// @brief Fits an open curve to Γ (see the file comment), resampled to settings.samples points.
/// @param curve a well-formed curve skeleton [m], replaced by the fitted one.
/// @param targetLength L of E_shape [m], > 0.
/// @throws InputError naming "skeleton", "target_length" or "settings.*".
FitReport fitCurve(Skeleton& curve, const FieldSampler& gamma, double targetLength, const FitSettings& settings = {});

/// @brief Fits a closed region to Γ (see the file comment), resampled to settings.samples points;
/// its outline never crosses itself.
/// @param region a well-formed region skeleton whose outline does not cross itself [m], replaced.
/// @param targetArea A of E_shape [m²], > 0.
/// @throws InputError naming "skeleton", "target_area" or "settings.*".
FitReport fitRegion(Skeleton& region, const FieldSampler& gamma, double targetArea, const FitSettings& settings = {});

/// @brief The discrete energy E of `curve` as it is (no resampling; Δu from its own points).
/// @throws InputError as fitCurve.
double curveEnergy(const Skeleton& curve, const FieldSampler& gamma, double targetLength, const FitSettings& settings = {});

/// @brief The discrete energy E of `region` as it is (no resampling; Δu from its own points).
/// @throws InputError as fitRegion.
double regionEnergy(const Skeleton& region, const FieldSampler& gamma, double targetArea, const FitSettings& settings = {});

/// @brief Unit direction of the contour of Γ through p: ∇Γ turned a quarter left; (1, 0) where
/// ∇Γ vanishes.
Vec2 contourDirection(const FieldSampler& gamma, Vec2 p);

/// @brief A straight curve of `length` [m] > 0 centred on `seed`, from seed − d length/2 to
/// seed + d length/2 with d = direction / |direction|, in `samples` >= 2 evenly spaced points.
/// @throws InputError naming "seed", "direction", "length" or "samples".
Skeleton initialCurve(Vec2 seed, Vec2 direction, double length, int samples);

/// @brief A counter-clockwise circle of `area` [m²] > 0 centred on `seed`, `samples` >= 3 points
/// (the polygon's own area is slightly smaller).
/// @throws InputError naming "seed", "area" or "samples".
Skeleton initialRegion(Vec2 seed, double area, int samples);

}  // namespace Atoll::ecosystem
