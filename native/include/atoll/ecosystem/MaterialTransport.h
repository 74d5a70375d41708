#pragma once
/// @file MaterialTransport.h
/// @brief Environmental materials (thesis §3.5.1): each material is a scalar field of
/// availability on a 2D grid, deposited and absorbed by environmental objects, carried by the warp
/// Φ, spread by diffusion and removed by decay, following the advection-diffusion-reaction
/// equation (3.7)
///   ∂M/∂t + Φ·∇M = D ∇²M − k M + S,
/// integrated with explicit Euler steps (3.8) until a steady state that is measured, not assumed.
///
/// Discretisation (every step, every cell):
///  - advection: first-order upwind differences of the advective form Φ·∇M as the thesis writes it
///    (M is carried along Φ; it is not compressed where Φ converges, so the total amount is
///    conserved by a divergence-free warp such as a uniform one);
///  - diffusion: the 5-point Laplacian;
///  - decay: −k M; source: S, the net rate of deposition minus absorption;
///  - explicit Euler with a step dt no longer than the positivity limit
///      dt <= 1 / (2 D (1/dx² + 1/dy²) + max over cells of (|Φx|/dx + |Φy|/dy) + k),
///    where every new value is a weighted mean of old values with non-negative weights summing to
///    1 − k dt: the scheme never overshoots, never creates negative values and is stable.
///
/// Boundaries: outside the grid there is no material. Diffusion carries material out across
/// the border (the domain opens onto an empty sea) and upwind inflow from outside brings none.
///
/// Absorption takes only what is there: a value that a negative source would drive below 0 is
/// clamped to 0.
///
/// The decay k: the thesis states k in ]0, 1]. A rate in [1/s] has no natural upper bound, so
/// we read this as the decay of one Euler step, k dt in ]0, 1], which the stable step always
/// gives; we require k > 0 (without decay there is no steady state).
///
/// Steady state: let rate = max over cells of |dM/dt| (the change of one step over dt) and
/// peak = max over cells of M. The field is steady when rate <= tolerance · k · peak. Because
/// the discrete operator loses at least k of every unit per second, ‖M − M*‖∞ <= rate / k, so a
/// steady field lies within tolerance · peak of the exact discrete steady state M* everywhere.
/// transportToSteadyState does not step through time to reach it: it solves the steady equations
/// of the same discrete operator (the fixed point of one Euler step, clamped at 0) by red-black
/// projected successive over-relaxation, starting from the field given, and measures the rate
/// above after every sweep; the criterion, and so the bound, are the Euler scheme's. The
/// over-relaxation factor is the optimal one of a symmetric problem whose Jacobi iteration
/// contracts as this one's does (at most 1.9); when the residual grows twice in a row (a strong
/// warp), it is brought halfway back to 1 (Gauss-Seidel). A field already steady takes no sweep.
///
/// Determinism: each Euler step is a Jacobi update into a second buffer, split over rows; each
/// half sweep of the solver updates the cells of one colour from the other colour's only. The
/// results are the same bit for bit for any number of threads.
#include "atoll/core/Grid.h"
#include "atoll/core/Vec2.h"

namespace Atoll::ecosystem {

/// @brief How one environmental material moves (thesis §3.5.1: mass m, fluid factor ν,
/// diffusion D, decay k).
struct MaterialProperties {
  /// @brief m: speed per unit slope at which the material slides downhill [m/s]; 0: it does not
  /// slide, negative: it rises up the slopes.
  double mass = 0.0;
  /// @brief ν: share of the current's velocity the material travels with [1].
  double fluidFactor = 0.0;
  /// @brief D: diffusion coefficient [m²/s], >= 0.
  double diffusion = 1.0;
  /// @brief k: decay rate [1/s], > 0.
  double decay = 0.1;
};

/// @brief When transportToSteadyState stops.
struct TransportSettings {
  /// @brief Steady when max|dM/dt| <= tolerance · k · max M [1], > 0 (see the file comment: the
  /// field is then within tolerance · max M of the exact steady state).
  double tolerance = 1e-4;
  /// @brief Most solver sweeps to take before giving up [1], >= 1.
  int maxSteps = 100000;
  /// @brief Euler step [s]; 0: 0.9 times the stable limit. A step above the limit is an error.
  double timeStep = 0.0;
};

/// @brief What a transport run did.
struct TransportReport {
  int steps = 0;        ///< Euler steps taken (transportFor), solver sweeps (transportToSteadyState) [1]
  double time = 0.0;    ///< simulated time (transportFor; 0 for transportToSteadyState) [s]
  double rate = 0.0;    ///< max|dM/dt| at the end [amount/(m² s)]
  double peak = 0.0;    ///< max M at the end (transportFor: before its last step) [amount/m²]
  bool steady = false;  ///< the last step met the steady-state criterion
};

/// @brief The warp of a material, Φ = −m ∇H + ν W [m/s].
///
/// The thesis writes Φ = m ∇H + ν W; ∇H points uphill, and a material with mass slides downhill,
/// so we take −m ∇H (a positive mass moves down the slopes). ∇H is taken by central differences,
/// one-sided at the borders, and is 0 along an axis with a single sample.
/// @param heights terrain heights H [m]; its geometry is the warp's.
/// @param currents water velocity W [m/s] on the same samples, or null for still water.
Grid<Vec2> materialWarp(const Grid<float>& heights, const Grid<Vec2>* currents, const MaterialProperties& material);

/// @brief The largest Euler step [s] that keeps the scheme positive and stable on `geometry`
/// with this warp and material (the limit of the file comment).
double stableTimeStep(const GridGeometry& geometry, const Grid<Vec2>& warp, const MaterialProperties& material);

/// @brief Solves for the steady state (see the file comment) until the field is steady or
/// settings.maxSteps sweeps are taken.
/// @param field availability M [amount/m²], >= 0: the initial state (a warm start from the
///   previous ecosystem iteration), replaced by the final state.
/// @param source net rate S, deposition minus absorption [amount/(m² s)], any sign, on the
///   field's samples.
/// @param warp Φ [m/s] on the field's samples (see materialWarp).
TransportReport transportToSteadyState(Grid<double>& field, const Grid<double>& source, const Grid<Vec2>& warp,
                                       const MaterialProperties& material, const TransportSettings& settings = {});

/// @brief Runs the transport for `duration` [s], >= 0, in equal Euler steps no longer than
/// timeStep [s] (0: 0.9 times the stable limit). The report's `steady` uses the default
/// tolerance of TransportSettings. Arguments as transportToSteadyState.
TransportReport transportFor(Grid<double>& field, const Grid<double>& source, const Grid<Vec2>& warp,
                             const MaterialProperties& material, double duration, double timeStep = 0.0);

/// @brief Adds a Gaussian bump of standard deviation `sigma` [m] centred on `centre` [m] to
/// `rate`, scaled so that its values times the cell area sum to `amount` exactly (a deposition
/// rate of `amount` [amount/s] in all, or an absorption when negative) — how an environmental
/// object deposits around a point of its skeleton. The bump is normalised on the sample lattice
/// and cut at 4 sigma (at least one cell); the part that falls outside the grid is lost.
void addGaussian(Grid<double>& rate, Vec2 centre, double sigma, double amount);

}  // namespace Atoll::ecosystem
