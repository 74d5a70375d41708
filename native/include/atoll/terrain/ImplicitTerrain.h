#pragma once
/// @file ImplicitTerrain.h
/// @brief An implicit terrain (thesis §5.5.3): a signed distance function f [m] (f < 0 inside the
/// ground, f > 0 in air or water) built from analytic primitives, eroded by metaballs (eq. 5.13)
/// that are kept in a spatial hash so that f stays cheap to evaluate as thousands accumulate.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <unordered_map>
#include <vector>

#include "atoll/core/Grid.h"
#include "atoll/core/Grid3.h"
#include "atoll/terrain/ErodibleTerrain.h"

namespace Atoll::terrain {

/// @brief A signed distance function f(p) [m] of the ground: negative inside, positive outside.
/// A small tree of analytic primitives combined by min (union) and max (intersection,
/// difference). Immutable and cheap to copy (the tree is shared); safe to evaluate from many
/// threads at once. Evaluation allocates nothing.
class Sdf {
 public:
  /// @brief Node of the tree; implementations are private to ImplicitTerrain.cpp.
  struct Node;

  /// @brief The empty shape: no ground anywhere (f = +infinity).
  Sdf() = default;

  /// @brief Ground below the horizontal plane z = height [m]: f = z - height (exact).
  static Sdf halfSpaceBelow(double height);
  /// @brief A ball of ground: f = |p - center| - radius (exact). radius [m] > 0.
  static Sdf sphere(const Vec3& center, double radius);
  /// @brief An axis-aligned box of ground [m] (exact distance, inside and outside); min < max.
  static Sdf box(const Vec3& min, const Vec3& max);
  /// @brief Ground below a height field h(x, y) [m] (bilinear, clamped beyond its border):
  /// f = (z - h(x, y)) cos(theta), theta the local slope angle, cos(theta) = 1 / sqrt(1 + |grad h|^2),
  /// grad h the central differences at the samples interpolated bilinearly (so f is continuous).
  /// That is the distance to the tangent plane: exact on planes, approximate on curved ground
  /// (and farther than a few cells from the surface). Needs at least 2 x 2 finite samples.
  static Sdf heightField(const Grid<float>& heights);
  /// @brief Any function of space [m], e.g. a construction tree of the implicit engine.
  /// @param lipschitz a bound on |grad f| [1] (1 for a true distance); sphere tracing divides
  /// its steps by it. The function must be safe to call from many threads at once.
  static Sdf function(std::function<double(const Vec3&)> f, double lipschitz = 1.0);

  /// @brief Union of the grounds: min(a, b).
  static Sdf unionOf(const Sdf& a, const Sdf& b);
  /// @brief Intersection of the grounds: max(a, b).
  static Sdf intersectionOf(const Sdf& a, const Sdf& b);
  /// @brief Ground of a with the ground of b carved out: max(a, -b).
  static Sdf differenceOf(const Sdf& a, const Sdf& b);

  /// @brief f(p) [m]; +infinity for the empty shape.
  double operator()(const Vec3& p) const;
  /// @brief Bound on |grad f| [1] used to size sphere-tracing steps (1 for exact distances).
  double lipschitz() const;
  /// @brief True for the empty shape.
  bool empty() const { return !node_; }

 private:
  explicit Sdf(std::shared_ptr<const Node> node) : node_(std::move(node)) {}
  std::shared_ptr<const Node> node_;
};

/// @brief One erosion metaball (eq. 5.13): a change of matter `volume` spread in a ball.
struct Metaball {
  Vec3 center{0.0};   ///< c [m]
  double radius = 0;  ///< R [m]
  double volume = 0;  ///< Q [m^3]: > 0 deposition (more ground), < 0 detachment (a hole)
};

/// @brief Tuning of an ImplicitTerrain; every length defaults (when 0) to a fraction of the
/// diagonal D of the bounds.
struct ImplicitTerrainOptions {
  double minStep = 0.0;           ///< smallest sphere-tracing step [m]; 0: 1e-4 D. Features thinner than it may be missed
  double maxStep = 0.0;           ///< largest sphere-tracing step [m]; 0: 0.02 D
  double surfaceTolerance = 0.0;  ///< the crossing is refined until the bracket or |f| is below it [m]; 0: 1e-9 D
  double gradientStep = 0.0;      ///< central-difference step of normal() [m]; 0: 1e-5 D
  int volumeResolution = 128;     ///< samples along the longest side of the bounds for the base volume estimate [1], >= 2
  /// @brief First cell size of the metaball hash [m]; 0: twice the first metaball's radius. The
  /// hash is rebuilt with larger cells (at least twice the radius) when a larger metaball comes.
  double metaballCellSize = 0.0;
  std::function<double(const Vec3&)> hardness;  ///< optional hardness field [1] (default 1 everywhere); must be thread-safe
};

/// @brief An SDF terrain eroded by metaballs: f~(p) = f(p) - sum_i Delta f_i(p) (the thesis'
/// composition g(f, metaball) = f + metaball with metaball = -Delta f), with
///   Delta f_i(p) = 3 Q_i / (pi R_i^3) (1 - d / R_i)   for d = |p - c_i| < R_i, 0 beyond.
/// The thesis prints 3Q/pi (1 - d)/R (eq. 5.13); we normalise the cone so that its volume
/// integral over the ball is exactly Q (the integral of (1 - d/R) over the ball is pi R^3 / 3), so
/// deposition (Q > 0) lowers f (more ground) and detachment (Q < 0) raises it (a hole).
/// Metaballs are stored in a uniform spatial hash of cubic cells (twice the largest radius so
/// far, or ImplicitTerrainOptions::metaballCellSize), each metaball listed in every cell its
/// bounding box touches (at most 8): evaluating f~ looks up one cell only.
class ImplicitTerrain final : public ErodibleTerrain {
 public:
  /// @param base the uneroded ground; must not be empty.
  /// @param bounds region where the terrain is defined [m] (min < max); also the region of the
  /// base volume estimate.
  /// @throws InputError naming the field for an empty base, bad bounds or bad options.
  ImplicitTerrain(Sdf base, const Box3& bounds, ImplicitTerrainOptions options = {});

  /// @brief False: metaballs change matter in the full sphere.
  double contactVolume(double radius) const override { return sphereVolume(radius); }
  Box3 bounds() const override { return bounds_; }
  /// @brief f~(p) < 0.
  bool inside(const Vec3& p) const override { return value(p) < 0.0; }
  /// @brief Sphere tracing from a to b with steps max(f / L, minStep), L a local bound on
  /// |grad f~| (the base's plus the slopes 3|Q|/(pi R^4) of the metaballs that come within the
  /// step; steps never leave the current hash cell nor exceed maxStep), then regula falsi
  /// (Illinois) on the first sign change down to surfaceTolerance. The point returned is the
  /// inside end of the bracket; if a is already inside, the hit is a itself (t = 0). Allocates
  /// nothing.
  std::optional<GroundHit> intersect(const Vec3& a, const Vec3& b) const override;
  /// @brief Normalised central-difference gradient of f~ at p; +Z where the gradient vanishes.
  Vec3 normal(const Vec3& p) const override;
  /// @brief The hardness field of the options, 1 without one.
  double hardness(const Vec3& p) const override;
  /// @brief Appends the metaball (center [m], radius [m] > 0, volume Q [m^3]) and returns the
  /// change of the terrain's volume it made, measured on the zero set (a lattice of 6^3 samples
  /// across the ball, smooth occupancy): Q where the ground is a plane of a signed distance
  /// through the centre, different where it is curved, steep or nearly filled. A zero volume
  /// adds nothing.
  /// @throws InputError for a non-finite center or volume or a non-positive radius.
  double applyChange(const Vec3& center, double radius, double volume) override;
  /// @brief Base volume estimate + the sum of the metaballs' changes (what applyChange
  /// returned) [m^3]. The base part counts the cell-centred samples of a grid over the bounds
  /// (volumeResolution along the longest side, cubic cells) with f < 0, computed once at
  /// construction. The metaball part is each ball's change of the zero set, sampled when it was
  /// added: what the particles carried, so the mass balance of a run closes on the geometry.
  double matterVolume() const override { return baseVolume_ + metaballVolume_; }
  std::string name() const override { return "implicit terrain"; }
  TerrainState state(const Grid3Geometry& voxels) const override;

  /// @brief f~(p) [m]: base SDF minus the metaball kernels around p. Allocates nothing.
  double value(const Vec3& p) const;
  /// @brief The uneroded SDF f [m].
  const Sdf& base() const { return base_; }
  /// @brief Every metaball added so far, in the order of applyChange.
  std::vector<Metaball> metaballs() const { return metaballs_; }
  /// @brief Number of metaballs added so far.
  std::size_t metaballCount() const { return metaballs_.size(); }
  /// @brief How many metaballs evaluating f~ at p looks at (those listed in p's hash cell).
  std::size_t metaballsVisited(const Vec3& p) const;
  /// @brief Current size of a cell of the metaball hash [m] (0 before the first metaball).
  double metaballCellSize() const { return cellSize_; }
  /// @brief Base volume estimate [m^3] (see matterVolume).
  double baseVolume() const { return baseVolume_; }

  /// @brief f~ at every sample of `geometry` [m], in parallel; the same whatever the thread count.
  /// @throws InputError for empty sizes or a non-positive voxel size.
  Grid3<float> sample(const Grid3Geometry& geometry) const;
  /// @brief Occupancy [0, 1] of the samples of `geometry`: densityFromDistance(f~, voxelSize).
  Grid3<float> sampleDensity(const Grid3Geometry& geometry) const;

  /// @brief Amplitude 3 Q / (pi R^2) of a metaball's kernel [m] (R [m], Q [m^3]): the one that
  /// moves a plane of a signed distance through the ball's centre by the volume Q. (Eq. 5.13
  /// reads 3 Q / pi (1 - d) / R, the ball's integral; on a distance field it moves the surface
  /// by Q / R, not Q.)
  static double metaballAmplitude(double radius, double volume);
  /// @brief Delta f(p) of one metaball [m-like units of f]: amplitude (1 - d / R) for d < R, else 0.
  static double metaballKernel(const Metaball& ball, const Vec3& p);
  /// @brief Density [0, 1] of a voxel of size voxelSize [m] whose centre is at signed distance
  /// f [m]: clamp(0.5 - f / voxelSize, 0, 1) (1 deep inside, 0 well outside, 0.5 on the surface).
  static float densityFromDistance(double f, double voxelSize);

 private:
  struct PackedBall {
    Vec3 center;
    double radius;
    double amplitude;  // 3 Q / (pi R^3)
    double slope;      // |amplitude| / R: the largest |grad| of the kernel
  };
  struct Cell {
    std::vector<PackedBall> balls;  // in the order of applyChange
  };
  struct Probe {
    double f;         // f~ at the point [m]
    double safeStep;  // along the direction, f~ stays positive at least this far (if f > 0) [m]
  };

  static PackedBall pack(const Metaball& m);
  // f~ at p and a safe sphere-tracing step along dir, at most `remaining` [m].
  Probe probe(const Vec3& p, const Vec3& dir, double remaining) const;
  double refineCrossing(const Vec3& a, const Vec3& dir, double lo, double flo, double hi, double fhi) const;
  std::int64_t cellCoordinate(double x, double origin) const;
  std::uint64_t cellKey(std::int64_t i, std::int64_t j, std::int64_t k) const;
  void registerBall(const PackedBall& ball);
  double zeroSetChange(const PackedBall& ball) const;
  void rebuildHash(double cellSize);

  Sdf base_;
  Box3 bounds_;
  ImplicitTerrainOptions options_;
  double baseLipschitz_ = 1.0;
  double baseVolume_ = 0.0;
  double metaballVolume_ = 0.0;
  double cellSize_ = 0.0;
  std::vector<Metaball> metaballs_;
  std::unordered_map<std::uint64_t, Cell> cells_;
};

}  // namespace Atoll::terrain
