#pragma once
/// @file Kelvinlets.h
/// @brief The water-current modifiers of the environmental objects (thesis §3.5.3): regularized
/// Kelvinlets (de Goes & James 2017) of the "scale" (obstruction) and "grab" (diversion) kinds,
/// centred on points or on curves, summed into the velocity field W_objects (SumFlow.h adds it
/// to the others: W = W_user + W_simulation + W_objects).
///
/// Closed forms, with a = 1 / (4 pi mu), b = a / (4 (1 - nu)), r_eps = sqrt(|r|^2 + eps^2):
///   grab:  g_eps(r) = [ (a - b) / r_eps I + b / r_eps^3 r r^T + a eps^2 / (2 r_eps^3) I ] F
///   scale: s_eps(r) = (2b - a) (1 / r_eps^3 + 3 eps^2 / (2 r_eps^5)) s r
/// Deviation from the thesis: it prints the scale brush's second term as 1 / (2 r_eps^5), which
/// is not homogeneous in length (1/m^3 against 1/m^5); the term here is de Goes & James' own,
/// 3 eps^2 / (2 r_eps^5). It is also the divergence of the grab brush divided by r.F, which is
/// how the tests check it.
///
/// Signs (as the thesis writes u_o(p) = s_eps(q - p) + g_eps(p - q), q the Kelvinlet's centre):
/// g_eps is even in r, so its argument's sign does not matter and g_eps(0) = ((a - b) / eps +
/// a / (2 eps)) F is along F (1.5 a - b >= a > 0): a grab diverts the current along F. For
/// 0 <= nu < 0.5, 2b - a < 0, so s_eps(q - p) = (a - 2b) s (p - q) (...) points away from q for
/// s > 0: a positive scale pushes the current away from the object (obstruction), a negative
/// one draws it in.
///
/// Units and the artist's parameters: these velocities are added to the currents [m/s], so
/// each Kelvinlet is given a peak speed, `strength` [m/s] (the thesis' weight lambda_o is folded
/// into it), and its force is solved from it:
///   grab:  |F| = strength eps / (1.5 a - b), so that |g_eps(0)| = strength; |g_eps| is largest
///          at the centre (both eigenvalues of the matrix decrease with |r|);
///   scale: the field is zero at the centre and largest on the sphere |r| = rho* eps,
///          rho*^2 = (sqrt(69) - 7) / 4 (rho* ~ 0.5715), where |s_eps| = |(2b - a) s| C / eps^2,
///          C ~ 0.797; s is chosen so that this maximum is |strength|, outward for strength > 0.
/// With this normalisation mu cancels: it only scales the raw closed forms (a stiffer medium
/// moves less under the same force). nu shapes the grab brush (b / a = 1 / (4 (1 - nu)) from 1/4
/// to 1/2) and does not change the normalised scale brush at all (2b - a only scales it).
/// Default nu = 0.5: water is incompressible and the grab brush is then divergence-free (its
/// divergence is (2b - a)(...) r.F); the raw scale brush vanishes there (a volume change is
/// impossible in an incompressible medium), which is why the scale kind is normalised by its
/// shape, not through (2b - a): an obstruction is a source the incompressible model lacks.
///
/// Curves: q is the closest point of the polyline to p (ties go to the first segment), the
/// grab force is along the unit tangent of that segment in drawing order (first point to
/// last), the scale force radial from q. The tangent jumps at the polyline's corners.
///
/// The formulas are 3D; the ecosystem's horizontal currents use z = 0 (points and curves in the
/// plane of the evaluation points).
#include <cstdint>
#include <memory>
#include <vector>

#include "atoll/core/Vec2.h"
#include "atoll/core/Vec3.h"
#include "atoll/flow/FlowField.h"

namespace Atoll::flow {

/// @brief Kind of a regularized Kelvinlet brush.
enum class KelvinletKind {
  Scale,  ///< obstruction: radial, away from the centre for a positive strength
  Grab,   ///< diversion: along the direction (or the curve's tangent)
};

/// @brief Grab Kelvinlet g_eps(r) [m/s per unit of F as given]: the closed form above.
/// @param r evaluation point minus centre [m]; @param eps radius [m], > 0 and finite;
/// @param force F; @param mu shear modulus, > 0 and finite; @param nu Poisson ratio in [0, 0.5].
/// @throws InputError naming "r", "radius", "force", "mu" or "nu".
Vec3 grabKelvinlet(const Vec3& r, double eps, const Vec3& force, double mu, double nu);

/// @brief Scale Kelvinlet s_eps(r): the closed form above (de Goes & James' second term).
/// @param r evaluation point minus centre [m] (the thesis evaluates it at q - p);
/// @param eps radius [m], > 0 and finite; @param s scale factor, finite; mu, nu as for grab.
/// @throws InputError naming "r", "radius", "s", "mu" or "nu".
Vec3 scaleKelvinlet(const Vec3& r, double eps, double s, double mu, double nu);

/// @brief A Kelvinlet centred on a point (e.g. a rock, a coral head).
struct PointKelvinlet {
  Vec3 centre{0.0};                           ///< q [m]
  KelvinletKind kind = KelvinletKind::Scale;  ///< obstruction or diversion
  double radius = 1.0;                        ///< eps, regularisation radius [m], > 0
  double strength = 0.1;                      ///< peak speed [m/s]; negative reverses the field
  Vec3 direction{1.0, 0.0, 0.0};              ///< grab only: direction of F (normalised), non-zero
  double mu = 1.0;                            ///< shear modulus [1], > 0; cancels (see the file comment)
  double nu = 0.5;                            ///< Poisson ratio [1] in [0, 0.5]; shapes the grab brush
};

/// @brief A Kelvinlet along a curve (e.g. a reef crest, a sea-grass edge): at p, the Kelvinlet
/// centred on the closest point of the polyline, grab along the tangent of its segment.
struct CurveKelvinlet {
  std::vector<Vec3> polyline;                ///< points in drawing order [m], >= 2, not all equal
  KelvinletKind kind = KelvinletKind::Grab;  ///< obstruction or diversion
  double radius = 1.0;                       ///< eps [m], > 0
  double strength = 0.1;                     ///< peak speed [m/s]; negative reverses the field
  double mu = 1.0;                           ///< shear modulus [1], > 0; cancels
  double nu = 0.5;                           ///< Poisson ratio [1] in [0, 0.5]
};

/// @brief Peak of the scale brush's shape: max over rho of rho (1 / rho_eps^3 + 3 / (2 rho_eps^5))
/// at eps = 1, i.e. C above (~ 0.797); reached at rho* (~ 0.5715).
double scaleKelvinletPeakShape();
/// @brief rho* = sqrt((sqrt(69) - 7) / 4): where the scale brush is fastest, in radii.
double scaleKelvinletPeakRadius();

/// @brief W_objects(p) = sum of the Kelvinlets' normalised velocities [m/s] (file comment).
/// Cut-off: a Kelvinlet is skipped at distances |p - q| >= R where its speed is below
/// cutoffFraction times its peak everywhere beyond (R solved once per Kelvinlet on the bound
/// over directions; for grab R ~ eps / cutoffFraction, the field decays like 1 / |r|; for scale
/// R ~ eps / sqrt(C cutoffFraction), ~ 1 / |r|^2). Each Kelvinlet's velocity thus changes by
/// less than cutoffFraction |strength|. Curves are skipped by their bounding box grown by R.
/// Immutable after construction: velocity() is safe from many threads.
class KelvinletFlow final : public FlowField {
 public:
  /// @param cutoffFraction in [0, 1); 0 evaluates every Kelvinlet everywhere.
  /// @throws InputError naming "points[i].<field>", "curves[i].<field>" (radius, strength,
  /// direction, mu, nu, centre, polyline[k]) or "cutoffFraction".
  KelvinletFlow(const std::vector<PointKelvinlet>& points, const std::vector<CurveKelvinlet>& curves,
                double cutoffFraction = 1e-3);
  Vec3 velocity(const Vec3& p) const override;
  /// @brief Cut-off distance of point Kelvinlet i [m] (infinite without cut-off).
  double pointCutoff(std::size_t i) const { return points_[i].cutoff; }
  /// @brief Cut-off distance of curve Kelvinlet i [m] (infinite without cut-off).
  double curveCutoff(std::size_t i) const { return curves_[i].brush.cutoff; }

 private:
  // One normalised brush: velocity at r = p - q is
  //   grab:  (c1 / r_eps + c2 eps^2 / r_eps^3) F + c3 / r_eps^3 (r.F) r
  //   scale: k (1 / r_eps^3 + 1.5 eps^2 / r_eps^5) r
  struct Brush {
    KelvinletKind kind;
    double eps2;
    double c1, c2, c3;  // grab: a - b, a / 2, b (F carries the peak normalisation)
    double k;           // scale: strength eps^2 / C
    double cutoff;      // [m]
    Vec3 at(const Vec3& r, const Vec3& force) const;
  };
  struct Point : Brush {
    Vec3 centre;
    Vec3 force;
  };
  struct Curve {
    Brush brush;
    std::vector<Vec3> points;
    std::vector<Vec3> tangents;  // unit tangent of segment k times |F| (grab)
    Box3 reach;                  // bounding box grown by the cut-off
  };
  std::vector<Point> points_;
  std::vector<Curve> curves_;
  // Point Kelvinlets by where they reach: a grid of buckets over XY, each listing (in index
  // order) the points whose cut-off disc overlaps it and those without a cut-off; beyond the
  // grid only the latter (`everywhere`). velocity() sums the same points in the same order as a
  // scan of all of them would, so the result is the same to the bit.
  std::vector<std::vector<std::uint32_t>> buckets_;
  std::vector<std::uint32_t> everywhere_;
  Vec2 bucketOrigin_{0.0, 0.0};
  double bucketSize_ = 0.0;
  int bucketsX_ = 0, bucketsY_ = 0;
  void bucketPoints();
  const std::vector<std::uint32_t>& pointsNear(const Vec3& p) const;
};

}  // namespace Atoll::flow
