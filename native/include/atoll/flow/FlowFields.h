#pragma once
/// @file FlowFields.h
/// @brief Velocity fields v_fluid of eq. 5.10 beyond the uniform one: analytic meanders (Table 5.1),
/// user strokes (eq. 2.3 in 3D), dense grids (imported VDB vector grids, solver outputs), the
/// terrain-warped wind of Desertscape (Paris et al. 2019, thesis §3.5.3) and a Stam (1999)
/// stable-fluids solver around a terrain. All velocity() calls are thread-safe and allocate nothing.
#include <cstdint>
#include <functional>
#include <vector>

#include "atoll/core/Grid.h"
#include "atoll/core/Grid3.h"
#include "atoll/flow/FlowField.h"
#include "atoll/core/GroundQuery.h"

namespace Atoll::flow {

// ---------------------------------------------------------------------------------------------
/// @brief The meander field of Table 5.1, footnote 1: v(p) = speed * (0, sin(wavenumber * x), 0).
/// The thesis writes (0, sin(p_x), 0): wavenumber 1 [1/m] and speed 1 [m/s].
class MeanderFlow final : public FlowField {
public:
  /// @param wavenumber k [1/m] (wavelength 2 pi / k), finite.
  /// @param speed peak lateral speed [m/s], finite.
  /// @throws InputError for non-finite values.
  explicit MeanderFlow(double wavenumber = 1.0, double speed = 1.0);
  Vec3 velocity(const Vec3& p) const override;
  double wavenumber() const { return wavenumber_; }
  double speed() const { return speed_; }

private:
  double wavenumber_, speed_;
};

// ---------------------------------------------------------------------------------------------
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
FlowStroke planarStroke(const std::vector<Vec2>& points, double height, double speed, double sigma,
                        double verticalSigma = 0.0);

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
  std::vector<Curve> curves_;
  Grid3<Vec3> raster_;  // node (i, j, k) at region.min + (i h, j h, k h_z)
  double spacing_ = 0.0, verticalSpacing_ = 0.0;
  Box3 region_;
};

// ---------------------------------------------------------------------------------------------
/// @brief What a GridFlow answers outside its samples.
enum class OutsideGrid {
  Zero,   ///< no flow outside the box of the samples
  Clamp,  ///< the value at the nearest border sample
};

/// @brief Trilinear interpolation of a dense grid of velocities [m/s]; sample (i, j, k) lies at
/// geometry.position(i, j, k). Exact on fields linear in x, y and z. Imported VDB vector grids
/// and StableFluids outputs become this.
class GridFlow final : public FlowField {
public:
  /// @param velocities the samples [m/s], all finite; every size >= 1 (a size of 1 is constant
  /// along that axis), voxel size > 0.
  /// @throws InputError naming the field for empty sizes, a bad voxel size or non-finite values.
  explicit GridFlow(Grid3<Vec3> velocities, OutsideGrid outside = OutsideGrid::Clamp);
  Vec3 velocity(const Vec3& p) const override;
  const Grid3<Vec3>& grid() const { return grid_; }
  OutsideGrid outside() const { return outside_; }

private:
  Grid3<Vec3> grid_;
  OutsideGrid outside_;
};

// ---------------------------------------------------------------------------------------------
/// @brief One smoothing scale of the terrain-warped wind.
struct WindScale {
  double radius;     ///< radius of the Gaussian smoothing of the heights [m]; sigma = radius / 2
  double weight;     ///< c_i [1]
  double deviation;  ///< k_i, deviation coefficient [1]
};

/// @brief Parameters of TerrainWindFlow (thesis §3.5.3, after Paris et al. 2019).
struct TerrainWindParams {
  Vec2 prevailingWind{10.0, 0.0};  ///< a: prevailing wind (direction and speed) [m/s]
  double venturi = 0.005;          ///< k_w: speed-up per metre of height above referenceHeight [1/m], >= 0 (our default; the thesis gives none)
  double referenceHeight = 0.0;    ///< height where the speed is |a| [m] (the water level for currents)
  /// @brief The two scales of the thesis and of Desertscape: radii 200 m and 50 m, weights 0.8
  /// and 0.2, deviation coefficients 30 and 5.
  std::vector<WindScale> scales{{200.0, 0.8, 30.0}, {50.0, 0.2, 5.0}};
  /// @brief True: keep the Venturi speed |v| and take only the direction from the warp (the
  /// warp turns the wind without speeding it up k_i-fold on steep slopes); false: the sum of
  /// §3.5.3 as it stands.
  bool preserveSpeed = true;
};

/// @brief The terrain-warped wind of Desertscape (Paris et al. 2019) as the thesis writes it (§3.5.3):
///   v(p)   = a (1 + k_w |H(p) - referenceHeight|)                                 (Venturi)
///   W(p)   = sum_i c_i Phi_i . v,
///   Phi_i . v = (1 - alpha_i) v + alpha_i k_i |v| grad(H~_i)^perp(p),   alpha_i = min(|grad H~_i(p)|, 1),
/// H~_i the heights smoothed by a Gaussian of sigma_i = radius_i / 2 (truncated at 3 sigma,
/// borders clamped), grad by central differences, grad^perp = (-dH/dy, dH/dx) turned so that
/// it points downwind (grad^perp . a >= 0): the wind is turned along the contour lines, around
/// relief. The thesis' k_i grad^perp is a slope [1]; it is multiplied by |v| here so that both
/// terms are velocities. alpha is clamped to 1 (slopes above 45 degrees warp fully). With
/// preserveSpeed, W is rescaled to |v|. The field is horizontal (W_z = 0) and the same at every
/// altitude; it is computed at the height-field samples and interpolated bilinearly (clamped
/// beyond the border). On flat ground at referenceHeight it is exactly a.
class TerrainWindFlow final : public FlowField {
public:
  /// @param heights the terrain height field [m] (at least 2 x 2 finite samples).
  /// @throws InputError naming the field for a bad grid or parameters (non-finite wind, negative
  /// venturi, no scale, non-positive radius, non-finite weight or deviation).
  explicit TerrainWindFlow(const Grid<float>& heights, const TerrainWindParams& params = {});
  Vec3 velocity(const Vec3& p) const override;
  /// @brief W at height-field sample (i, j) [m/s].
  Vec2 windAt(int i, int j) const { return wind_(i, j); }
  /// @brief W at every sample of `geometry` (the same at every altitude) [m/s], e.g. to save as
  /// a VDB vector grid or to feed a GridFlow.
  Grid3<Vec3> toGrid(const Grid3Geometry& geometry) const;

private:
  Grid<Vec2> wind_;
};

// ---------------------------------------------------------------------------------------------
/// @brief Parameters of the stable-fluids solver.
struct StableFluidsParams {
  Grid3Geometry grid;                ///< cells: centre of cell (i, j, k) at grid.position(i, j, k); sizes >= 2, voxelSize > 0 [m]
  Vec3 inflowVelocity{5.0, 0.0, 0.0};  ///< velocity entering the domain and far-field value [m/s], non-zero horizontal part
  int steps = 50;                    ///< time steps towards a quasi-steady field [1], >= 0
  double timeStep = 0.0;             ///< [s]; 0: voxelSize / |inflowVelocity| (one cell per step)
  int pressureIterations = 40;       ///< most conjugate-gradient iterations per step [1], >= 1 (warm-started)
  int finalPressureIterations = 400; ///< most iterations of the last projection, before the field is returned [1], >= 0
  /// @brief A step's iterations stop when no fluid cell's net outflow (divergence * voxelSize)
  /// exceeds stepTolerance * |inflowVelocity| [1], >= 0.
  double stepTolerance = 1e-3;
  double pressureTolerance = 1e-5;   ///< the same for the final projection [1], >= 0
};

/// @brief Stam's stable fluids (1999) on a staggered (MAC) grid around a terrain: semi-Lagrangian
/// advection of the face velocities, then a pressure projection solved by conjugate gradients
/// preconditioned by a multigrid V-cycle (2 x 2 x 2 aggregation, damped Jacobi smoothing),
/// warm-started from the previous step's pressure. No viscosity term: the numerical diffusion
/// of semi-Lagrangian advection plays its part at these resolutions.
/// Boundaries: the domain face the horizontal inflow enters by (the dominant horizontal axis of
/// inflowVelocity) holds inflowVelocity; the opposite face is an outflow (pressure 0); the four
/// other faces hold the normal component of inflowVelocity (0 for a flow along an axis: free
/// slip). Solid cells (solid(centre)) have zero velocity on all their faces. Fluid pockets the
/// outflow cannot be reached from (a closed cave) are solved with pure Neumann conditions; if
/// their fixed faces let flow in (an oblique inflow into a closed bay), that excess stays.
/// Every pass writes each cell or face from values of the previous pass only, and every sum adds
/// per-row partial sums in row order, so the result is bit-identical whatever the thread count.
class StableFluids {
public:
  /// @param solid true for points inside an obstacle (thread-safe; evaluated at cell centres).
  /// @throws InputError naming the field for bad parameters.
  StableFluids(const StableFluidsParams& params, const std::function<bool(const Vec3&)>& solid);
  /// @brief Solid cells are the cells whose centre is inside the terrain.
  StableFluids(const StableFluidsParams& params, const GroundQuery& ground);

  /// @brief One time step: advection then projection.
  void step();
  /// @brief params.steps steps then the final projection; returns velocityGrid().
  Grid3<Vec3> run();
  /// @brief Projects the current field with at most `iterations` conjugate-gradient iterations
  /// from a zero pressure, down to params.pressureTolerance (removes what divergence is left).
  void project(int iterations);

  /// @brief Velocity at the cell centres (mean of the two faces along each axis; 0 in solid
  /// cells) [m/s], on params.grid; wrap it in a GridFlow.
  Grid3<Vec3> velocityGrid() const;
  /// @brief X velocities on the faces normal to X [m/s]: (nx + 1) x ny x nz, face i between cells
  /// i - 1 and i, positioned by its own geometry.
  const Grid3<double>& faceVelocityX() const { return u_; }
  /// @brief Y velocities on the faces normal to Y [m/s]: nx x (ny + 1) x nz.
  const Grid3<double>& faceVelocityY() const { return v_; }
  /// @brief Z velocities on the faces normal to Z [m/s]: nx x ny x (nz + 1).
  const Grid3<double>& faceVelocityZ() const { return w_; }
  /// @brief 1 for solid cells, 0 for fluid, on params.grid.
  const Grid3<std::uint8_t>& solidCells() const { return solid_; }
  /// @brief Time step in use [s].
  double timeStep() const { return dt_; }
  /// @brief Conjugate-gradient iterations the last projection took (0: it was already within tolerance).
  int lastPressureIterations() const { return lastIterations_; }

private:
  void setup();
  void advect();
  void enforceFixedFaces();
  // Solves for the pressure that removes the divergence, starting from `pressure` (padded
  // layout of the fine level), and subtracts its gradient from the free faces.
  void solvePressure(int iterations, double tolerance, std::vector<double>& pressure);
  void vcycle(std::size_t level);

  // One level of the pressure multigrid: a 7-point operator on a grid padded by one ghost cell
  // on every side (ghosts hold 0 and have no connections), so stencils need no bounds checks.
  struct PressureLevel {
    int nx = 0, ny = 0, nz = 0;
    std::size_t px = 0, pxy = 0;  // padded strides along Y and Z
    int factor[3] = {1, 1, 1};    // aggregation factor from the finer level
    std::vector<double> diag, invDiag;  // 0 for solid and inactive cells
    std::vector<double> wx, wy, wz;     // weight of the connection to the +X, +Y, +Z neighbour
    std::vector<double> x, b, scratch;  // unknowns, right-hand side, work
    static PressureLevel sized(int nx, int ny, int nz);
    std::size_t index(int i, int j, int k) const { return (std::size_t(k) + 1) * pxy + (std::size_t(j) + 1) * px + std::size_t(i) + 1; }
    void finish();
    bool coarsenable() const;
    PressureLevel coarsen() const;
    void apply(const std::vector<double>& in, std::vector<double>& out) const;
    void residual();
    void jacobi();
  };

  StableFluidsParams params_;
  double dt_ = 0.0;
  Grid3<std::uint8_t> solid_;
  Grid3<double> u_, v_, w_;              // face velocities
  Grid3<double> fixedU_, fixedV_, fixedW_;  // fixed value of a face, NaN where the face is free
  Grid3<double> oldU_, oldV_, oldW_;     // advection: the velocities of the previous step
  std::vector<PressureLevel> levels_;    // fine pressure operator first, then coarser ones
  std::vector<double> solverScratch_[5]; // conjugate gradients: r, d, A d, preconditioned r, row sums
  int lastIterations_ = 0;
  std::vector<double> stepPressure_;     // last step's pressure * dt / (rho h), padded: the next step's first guess
};

/// @brief Convenience: runs StableFluids(params, solid) and returns its velocity grid [m/s].
Grid3<Vec3> solveStableFluids(const StableFluidsParams& params, const std::function<bool(const Vec3&)>& solid);

}  // namespace Atoll::flow
