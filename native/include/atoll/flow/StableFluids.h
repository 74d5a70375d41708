#pragma once
/// @file StableFluids.h
/// @brief A Stam (1999) stable-fluids solver around a terrain: a quasi-steady flow of air or
/// water past the relief, on a staggered grid, to be wrapped in a GridFlow.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "atoll/core/Grid3.h"
#include "atoll/core/GroundQuery.h"

namespace Atoll::flow {

/// @brief Parameters of the stable-fluids solver.
struct StableFluidsParams {
  Grid3Geometry grid;  ///< cells: centre of cell (i, j, k) at grid.position(i, j, k); sizes >= 2, voxelSize > 0 [m]
  Vec3 inflowVelocity{5.0, 0.0, 0.0};  ///< velocity entering the domain and far-field value [m/s], non-zero horizontal part
  int steps = 50;                      ///< time steps towards a quasi-steady field [1], >= 0
  double timeStep = 0.0;               ///< [s]; 0: voxelSize / |inflowVelocity| (one cell per step)
  int pressureIterations = 40;         ///< most conjugate-gradient iterations per step [1], >= 1 (warm-started)
  int finalPressureIterations = 400;   ///< most iterations of the last projection, before the field is returned [1], >= 0
  /// @brief A step's iterations stop when no fluid cell's net outflow (divergence * voxelSize)
  /// exceeds stepTolerance * |inflowVelocity| [1], >= 0.
  double stepTolerance = 1e-3;
  double pressureTolerance = 1e-5;  ///< the same for the final projection [1], >= 0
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
  // Its steps: the residual r = -b - A p of the warm start (b: the fluid cells' net outflow),
  // conjugate gradients down to `tolerance` [m/s], then u -= grad p on the free faces.
  void outflowResidual(std::vector<double>& pressure);
  void conjugateGradients(int iterations, double tolerance, std::vector<double>& pressure);
  void subtractPressureGradient(const std::vector<double>& pressure);
  void vcycle(std::size_t level);

  // One level of the pressure multigrid: a 7-point operator on a grid padded by one ghost cell
  // on every side (ghosts hold 0 and have no connections), so stencils need no bounds checks.
  struct PressureLevel {
    int nx = 0, ny = 0, nz = 0;
    std::size_t px = 0, pxy = 0;        // padded strides along Y and Z
    int factor[3] = {1, 1, 1};          // aggregation factor from the finer level
    std::vector<double> diag, invDiag;  // 0 for solid and inactive cells
    std::vector<double> wx, wy, wz;     // weight of the connection to the +X, +Y, +Z neighbour
    std::vector<double> x, b, scratch;  // unknowns, right-hand side, work
    static PressureLevel sized(int nx, int ny, int nz);
    std::size_t index(int i, int j, int k) const {
      return (std::size_t(k) + 1) * pxy + (std::size_t(j) + 1) * px + std::size_t(i) + 1;
    }
    void finish();
    bool coarsenable() const;
    PressureLevel coarsen() const;
    template <class F>
    void forCells(const F& f) const;                       // f(n) for every cell n, row by row
    double applyAt(const double* x, std::size_t n) const;  // (A x) at cell n
    void apply(const std::vector<double>& in, std::vector<double>& out) const;
    void residual();
    void jacobi();
    // Reductions over the active cells, per-row partial sums (in `partial`, ny * nz) combined in
    // row order: the same result whatever the thread count.
    double dot(const std::vector<double>& a, const std::vector<double>& b, std::vector<double>& partial) const;
    double maxAbs(const std::vector<double>& v, std::vector<double>& partial) const;
  };

  StableFluidsParams params_;
  double dt_ = 0.0;
  Grid3<std::uint8_t> solid_;
  Grid3<double> u_, v_, w_;                 // face velocities
  Grid3<double> fixedU_, fixedV_, fixedW_;  // fixed value of a face, NaN where the face is free
  Grid3<double> oldU_, oldV_, oldW_;        // advection: the velocities of the previous step
  std::vector<PressureLevel> levels_;       // fine pressure operator first, then coarser ones
  std::vector<double> solverScratch_[5];    // conjugate gradients: r, d, A d, preconditioned r, row sums
  int lastIterations_ = 0;
  std::vector<double> stepPressure_;  // last step's pressure * dt / (rho h), padded: the next step's first guess
};

/// @brief Convenience: runs StableFluids(params, solid) and returns its velocity grid [m/s].
Grid3<Vec3> solveStableFluids(const StableFluidsParams& params, const std::function<bool(const Vec3&)>& solid);

}  // namespace Atoll::flow
