#include "atoll/flow/StableFluids.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "FlowGrid.h"
#include "atoll/core/Error.h"

namespace Atoll::flow {

using detail::checkGeometry3;
using detail::finite;
using detail::str;
using detail::trilinear;

namespace {

constexpr double kFree = std::numeric_limits<double>::quiet_NaN();

Grid3Geometry faceGeometry(const Grid3Geometry& cells, int axis) {
  Grid3Geometry g = cells;
  if (axis == 0) ++g.nx;
  if (axis == 1) ++g.ny;
  if (axis == 2) ++g.nz;
  g.origin[axis] -= 0.5 * cells.voxelSize;
  return g;
}

// The dominant horizontal axis of the inflow: 0 (X) or 1 (Y).
int inflowAxis(const Vec3& u) { return std::abs(u.x) >= std::abs(u.y) ? 0 : 1; }

}  // namespace

StableFluids::StableFluids(const StableFluidsParams& params, const GroundQuery& ground)
    : StableFluids(params, [&ground](const Vec3& p) { return ground.inside(p); }) {}

StableFluids::StableFluids(const StableFluidsParams& params, const std::function<bool(const Vec3&)>& solid) : params_(params) {
  checkGeometry3(params.grid, "grid", 2);
  if (!finite(params.inflowVelocity)) throw InputError("inflow", "must be finite");
  if (params.inflowVelocity.x == 0.0 && params.inflowVelocity.y == 0.0)
    throw InputError("inflow", "needs a non-zero horizontal component (it picks the inflow face)");
  if (params.steps < 0) throw InputError("steps", "must be >= 0, got " + std::to_string(params.steps));
  if (!(params.timeStep >= 0.0) || !std::isfinite(params.timeStep))
    throw InputError("timeStep", "must be >= 0 and finite (0: automatic), got " + str(params.timeStep));
  if (params.pressureIterations < 1)
    throw InputError("pressureIterations", "must be >= 1, got " + std::to_string(params.pressureIterations));
  if (params.finalPressureIterations < 0)
    throw InputError("finalPressureIterations", "must be >= 0, got " + std::to_string(params.finalPressureIterations));
  if (!(params.stepTolerance >= 0.0) || !std::isfinite(params.stepTolerance))
    throw InputError("stepTolerance", "must be >= 0 and finite, got " + str(params.stepTolerance));
  if (!(params.pressureTolerance >= 0.0) || !std::isfinite(params.pressureTolerance))
    throw InputError("pressureTolerance", "must be >= 0 and finite, got " + str(params.pressureTolerance));
  if (!solid) throw InputError("solid", "is empty");

  const Grid3Geometry& g = params.grid;
  dt_ = params.timeStep > 0.0 ? params.timeStep : g.voxelSize / glm::length(params.inflowVelocity);
  solid_ = Grid3<std::uint8_t>(g, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, g.ny * g.nz), [&](const tbb::blocked_range<int>& r) {
    for (int row = r.begin(); row != r.end(); ++row) {
      const int j = row % g.ny, k = row / g.ny;
      for (int i = 0; i < g.nx; ++i) solid_(i, j, k) = solid(g.position(i, j, k)) ? 1 : 0;
    }
  });
  setup();
}

void StableFluids::setup() {
  const Grid3Geometry& g = params_.grid;
  const Vec3 U = params_.inflowVelocity;
  const int axisIn = inflowAxis(U);
  // Outflow: the face opposite the inflow, 0 = min side, 1 = max side of axisIn.
  const int outflowSide = U[axisIn] > 0.0 ? 1 : 0;
  const int n[3] = {g.nx, g.ny, g.nz};
  Grid3<double>* fixed[3] = {&fixedU_, &fixedV_, &fixedW_};
  Grid3<double>* comp[3] = {&u_, &v_, &w_};
  for (int a = 0; a < 3; ++a) {
    const Grid3Geometry fg = faceGeometry(g, a);
    *fixed[a] = Grid3<double>(fg, kFree);
    *comp[a] = Grid3<double>(fg, U[a]);
    Grid3<double>& fx = *fixed[a];
    tbb::parallel_for(tbb::blocked_range<int>(0, fg.nz), [&](const tbb::blocked_range<int>& r) {
      for (int k = r.begin(); k != r.end(); ++k)
        for (int j = 0; j < fg.ny; ++j)
          for (int i = 0; i < fg.nx; ++i) {
            int c[3] = {i, j, k};
            const int f = c[a];
            bool solidSide = false;
            if (f >= 1) {  // cell before the face
              int b[3] = {i, j, k};
              --b[a];
              solidSide |= solid_(b[0], b[1], b[2]) != 0;
            }
            if (f <= n[a] - 1) solidSide |= solid_(i, j, k) != 0;  // cell after the face
            double value = kFree;
            if (solidSide)
              value = 0.0;
            else if (f == 0 || f == n[a]) {
              const bool outflow = a == axisIn && (f == 0 ? 0 : 1) == outflowSide;
              if (!outflow) value = U[a];
            }
            fx(i, j, k) = value;
          }
    });
  }

  // Pressure operator of the fine level: weight 1 between fluid cells across a free face, and
  // the zero-pressure ghosts beyond the outflow in the diagonal.
  levels_.clear();
  levels_.push_back(PressureLevel::sized(g.nx, g.ny, g.nz));
  PressureLevel& fine = levels_.front();
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        if (solid_(i, j, k)) continue;
        const std::size_t at = fine.index(i, j, k);
        const int c[3] = {i, j, k};
        std::vector<double>* weight[3] = {&fine.wx, &fine.wy, &fine.wz};
        for (int a = 0; a < 3; ++a)
          for (int side = 0; side < 2; ++side) {
            int f[3] = {i, j, k};
            f[a] += side;  // face index: c on the min side, c + 1 on the max side
            if (!std::isnan((*fixed[a])(f[0], f[1], f[2]))) continue;
            fine.diag[at] += 1.0;
            if (side == 1 && c[a] + 1 < n[a]) (*weight[a])[at] = 1.0;
          }
      }
  fine.finish();
  while (levels_.back().coarsenable()) {
    PressureLevel coarser = levels_.back().coarsen();
    levels_.push_back(std::move(coarser));
  }
  stepPressure_.assign(levels_.front().diag.size(), 0.0);
  enforceFixedFaces();
}

void StableFluids::enforceFixedFaces() {
  Grid3<double>* comp[3] = {&u_, &v_, &w_};
  const Grid3<double>* fixed[3] = {&fixedU_, &fixedV_, &fixedW_};
  for (int a = 0; a < 3; ++a) {
    std::vector<double>& values = comp[a]->values();
    const std::vector<double>& f = fixed[a]->values();
    for (std::size_t n = 0; n < values.size(); ++n)
      if (!std::isnan(f[n])) values[n] = f[n];
  }
}

// ---- pressure levels: padded 7-point operators, multigrid-preconditioned conjugate gradients ----

namespace {

constexpr double kJacobiWeight = 0.8;  // damped Jacobi: smooths the high frequencies of a 7-point Laplacian
constexpr int kSmoothingSweeps = 2;    // before and after the coarse correction
constexpr int kCoarsestSweeps = 40;    // on the coarsest level (a few dozen cells)
constexpr std::size_t kCoarsestCells = 64;

// Runs f(j, k) for every row (j, k) of a grid, in parallel; each row is written by one task.
// Small grids (coarse levels) run serially: the same results, without the scheduling cost.
template <class F>
void forRows(int nx, int ny, int nz, const F& f) {
  if (std::size_t(nx) * std::size_t(ny) * std::size_t(nz) < 8192) {
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j) f(j, k);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<int>(0, ny * nz), [&](const tbb::blocked_range<int>& r) {
    for (int row = r.begin(); row != r.end(); ++row) f(row % ny, row / ny);
  });
}

}  // namespace

StableFluids::PressureLevel StableFluids::PressureLevel::sized(int nx, int ny, int nz) {
  PressureLevel l;
  l.nx = nx;
  l.ny = ny;
  l.nz = nz;
  l.px = std::size_t(nx) + 2;
  l.pxy = l.px * (std::size_t(ny) + 2);
  const std::size_t count = l.pxy * (std::size_t(nz) + 2);
  for (std::vector<double>* v : {&l.diag, &l.invDiag, &l.wx, &l.wy, &l.wz, &l.x, &l.b, &l.scratch}) v->assign(count, 0.0);
  return l;
}

void StableFluids::PressureLevel::finish() {
  for (std::size_t n = 0; n < diag.size(); ++n) invDiag[n] = diag[n] > 0.0 ? 1.0 / diag[n] : 0.0;
}

bool StableFluids::PressureLevel::coarsenable() const {
  return std::size_t(nx) * std::size_t(ny) * std::size_t(nz) > kCoarsestCells && (nx > 1 || ny > 1 || nz > 1);
}

// Aggregates of 2 x 2 x 2 cells (1 along an axis of size 1); the coarse operator is half the
// Galerkin product P^T A P with piecewise-constant P, which matches the rediscretised Laplacian
// on twice the spacing and stays symmetric and diagonally dominant.
StableFluids::PressureLevel StableFluids::PressureLevel::coarsen() const {
  const int fx = nx > 1 ? 2 : 1, fy = ny > 1 ? 2 : 1, fz = nz > 1 ? 2 : 1;
  PressureLevel c = sized((nx + fx - 1) / fx, (ny + fy - 1) / fy, (nz + fz - 1) / fz);
  c.factor[0] = fx;
  c.factor[1] = fy;
  c.factor[2] = fz;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::size_t n = index(i, j, k);
        if (diag[n] == 0.0) continue;
        const std::size_t C = c.index(i / fx, j / fy, k / fz);
        c.diag[C] += 0.5 * diag[n];
        const double w[3] = {wx[n], wy[n], wz[n]};
        const int to[3][3] = {{i + 1, j, k}, {i, j + 1, k}, {i, j, k + 1}};
        std::vector<double>* cw[3] = {&c.wx, &c.wy, &c.wz};
        for (int a = 0; a < 3; ++a) {
          if (w[a] == 0.0) continue;
          const std::size_t G = c.index(to[a][0] / fx, to[a][1] / fy, to[a][2] / fz);
          if (G == C)
            c.diag[C] -= w[a];  // inside the aggregate: 0.5 (w + w) off its diagonal
          else
            (*cw[a])[C] += 0.5 * w[a];
        }
      }
  c.finish();
  return c;
}

// (A x) at cell n of a level: the 7-point operator, ghosts included.
inline double StableFluids::PressureLevel::applyAt(const double* X, std::size_t n) const {
  return diag[n] * X[n] - (wx[n] * X[n + 1] + wx[n - 1] * X[n - 1] + wy[n] * X[n + px] + wy[n - px] * X[n - px] +
                           wz[n] * X[n + pxy] + wz[n - pxy] * X[n - pxy]);
}

// Runs f(n) for every cell n of the level (ghosts excluded), row by row as forRows does.
template <class F>
void StableFluids::PressureLevel::forCells(const F& f) const {
  forRows(nx, ny, nz, [&](int j, int k) {
    for (std::size_t n = index(0, j, k), e = n + std::size_t(nx); n < e; ++n) f(n);
  });
}

void StableFluids::PressureLevel::apply(const std::vector<double>& in, std::vector<double>& out) const {
  const double* X = in.data();
  forCells([&](std::size_t n) { out[n] = applyAt(X, n); });
}

// scratch = b - A x on the active cells, 0 elsewhere (ghosts included).
void StableFluids::PressureLevel::residual() {
  const double* X = x.data();
  forCells([&](std::size_t n) {
    const double ax = applyAt(X, n);
    scratch[n] = diag[n] > 0.0 ? b[n] - ax : 0.0;
  });
}

// One damped Jacobi sweep on A x = b: x <- x + w D^-1 (b - A x), through `scratch`.
void StableFluids::PressureLevel::jacobi() {
  const double* X = x.data();
  forCells([&](std::size_t n) {
    const double ax = applyAt(X, n);
    scratch[n] = X[n] + kJacobiWeight * invDiag[n] * (b[n] - ax);
  });
  x.swap(scratch);
}

double StableFluids::PressureLevel::dot(const std::vector<double>& a, const std::vector<double>& b,
                                        std::vector<double>& partial) const {
  forRows(nx, ny, nz, [&](int j, int k) {
    double s = 0.0;
    for (std::size_t n = index(0, j, k), e = n + std::size_t(nx); n < e; ++n) s += a[n] * b[n];
    partial[std::size_t(k) * ny + j] = s;
  });
  double sum = 0.0;
  for (double v : partial) sum += v;
  return sum;
}

double StableFluids::PressureLevel::maxAbs(const std::vector<double>& v, std::vector<double>& partial) const {
  forRows(nx, ny, nz, [&](int j, int k) {
    double m = 0.0;
    for (std::size_t n = index(0, j, k), e = n + std::size_t(nx); n < e; ++n) m = std::max(m, std::abs(v[n]));
    partial[std::size_t(k) * ny + j] = m;
  });
  double m = 0.0;
  for (double v2 : partial) m = std::max(m, v2);
  return m;
}

// x_0 = V-cycle(b_0): a symmetric positive definite approximation of A^-1 (the same damped
// Jacobi sweeps before and after, restriction = transpose of the piecewise-constant prolongation).
void StableFluids::vcycle(std::size_t l) {
  PressureLevel& L = levels_[l];
  std::fill(L.x.begin(), L.x.end(), 0.0);
  const bool coarsest = l + 1 == levels_.size();
  const int sweeps = coarsest ? kCoarsestSweeps : kSmoothingSweeps;
  for (int s = 0; s < sweeps; ++s) L.jacobi();
  if (coarsest) return;
  PressureLevel& C = levels_[l + 1];
  L.residual();
  // Restriction: each coarse cell sums its children, in a fixed order. Factors are 1 or 2.
  const int fx = C.factor[0], fy = C.factor[1], fz = C.factor[2];
  const int shiftX = fx - 1, shiftY = fy - 1, shiftZ = fz - 1;
  forRows(C.nx, C.ny, C.nz, [&](int J, int K) {
    for (int I = 0; I < C.nx; ++I) {
      double sum = 0.0;
      for (int dk = 0; dk < fz; ++dk)
        for (int dj = 0; dj < fy; ++dj)
          for (int di = 0; di < fx; ++di) {
            const int i = I * fx + di, j = J * fy + dj, k = K * fz + dk;
            if (i < L.nx && j < L.ny && k < L.nz) sum += L.scratch[L.index(i, j, k)];
          }
      const std::size_t N = C.index(I, J, K);
      C.b[N] = C.diag[N] > 0.0 ? sum : 0.0;
    }
  });
  vcycle(l + 1);
  forRows(L.nx, L.ny, L.nz, [&](int j, int k) {
    const double* coarse = C.x.data() + C.index(0, j >> shiftY, k >> shiftZ);
    const std::size_t row = L.index(0, j, k);
    for (int i = 0; i < L.nx; ++i)
      if (L.diag[row + i] > 0.0) L.x[row + i] += coarse[i >> shiftX];
  });
  for (int s = 0; s < sweeps; ++s) L.jacobi();
}

void StableFluids::project(int iterations) {
  if (iterations < 0) throw InputError("project.iterations", "must be >= 0, got " + std::to_string(iterations));
  std::vector<double> pressure(levels_.front().diag.size(), 0.0);
  solvePressure(iterations, params_.pressureTolerance, pressure);
}

void StableFluids::solvePressure(int iterations, double relativeTolerance, std::vector<double>& pressure) {
  PressureLevel& F = levels_.front();
  const std::size_t count = F.diag.size();
  for (int v = 0; v < 4; ++v) solverScratch_[v].assign(count, 0.0);
  solverScratch_[4].assign(std::size_t(F.ny) * std::size_t(F.nz), 0.0);
  lastIterations_ = 0;
  outflowResidual(pressure);
  conjugateGradients(iterations, relativeTolerance * glm::length(params_.inflowVelocity), pressure);
  subtractPressureGradient(pressure);
}

// System A p = -b, b the net outflow of each fluid cell [m/s] (divergence times the voxel
// size); after u -= grad p the net outflow is -r, r = -b - A p the residual. Solid cells hold
// pressure 0.
void StableFluids::outflowResidual(std::vector<double>& pressure) {
  PressureLevel& F = levels_.front();
  std::vector<double>& r = solverScratch_[0];
  std::vector<double>& q = solverScratch_[2];
  F.apply(pressure, q);
  forRows(F.nx, F.ny, F.nz, [&](int j, int k) {
    for (int i = 0; i < F.nx; ++i) {
      const std::size_t n = F.index(i, j, k);
      if (F.diag[n] == 0.0) {
        pressure[n] = 0.0;
        continue;
      }
      const double b = (u_(i + 1, j, k) - u_(i, j, k)) + (v_(i, j + 1, k) - v_(i, j, k)) + (w_(i, j, k + 1) - w_(i, j, k));
      r[n] = -b - q[n];
    }
  });
}

// Conjugate gradients on A p = -b from the residual r of the current pressure, preconditioned by
// a multigrid V-cycle, until no cell's net outflow exceeds `tolerance` [m/s] or after
// `iterations` iterations.
void StableFluids::conjugateGradients(int iterations, double tolerance, std::vector<double>& pressure) {
  PressureLevel& F = levels_.front();
  std::vector<double>& r = solverScratch_[0];
  std::vector<double>& d = solverScratch_[1];
  std::vector<double>& q = solverScratch_[2];
  std::vector<double>& z = solverScratch_[3];
  std::vector<double>& partial = solverScratch_[4];
  auto precondition = [&] {
    F.b = r;
    vcycle(0);
    z = F.x;
  };
  if (iterations > 0 && F.maxAbs(r, partial) > tolerance) {
    precondition();
    d = z;
    double rz = F.dot(r, z, partial);
    for (int it = 0; it < iterations && rz > 0.0; ++it) {
      lastIterations_ = it + 1;
      F.apply(d, q);
      const double dq = F.dot(d, q, partial);
      if (!(dq > 0.0)) break;
      const double alpha = rz / dq;
      F.forCells([&](std::size_t n) {
        pressure[n] += alpha * d[n];
        r[n] -= alpha * q[n];
      });
      if (F.maxAbs(r, partial) <= tolerance) break;
      precondition();
      const double rzNew = F.dot(r, z, partial);
      const double beta = rzNew / rz;
      rz = rzNew;
      F.forCells([&](std::size_t n) { d[n] = z[n] + beta * d[n]; });
    }
  }
}

// Subtract the pressure gradient on the free faces; the ghosts beyond the outflow hold 0.
void StableFluids::subtractPressureGradient(const std::vector<double>& pressure) {
  const PressureLevel& F = levels_.front();
  Grid3<double>* comp[3] = {&u_, &v_, &w_};
  const Grid3<double>* fixed[3] = {&fixedU_, &fixedV_, &fixedW_};
  for (int a = 0; a < 3; ++a) {
    Grid3<double>& c = *comp[a];
    const Grid3<double>& f = *fixed[a];
    const Grid3Geometry& fg = c.geometry();
    const std::size_t back = a == 0 ? 1 : a == 1 ? F.px : F.pxy;
    forRows(fg.nx, fg.ny, fg.nz, [&](int j, int k) {
      for (int i = 0; i < fg.nx; ++i) {
        if (!std::isnan(f(i, j, k))) continue;
        const std::size_t n = F.index(i, j, k);  // the cell after the face (a ghost past the max side)
        c(i, j, k) -= pressure[n] - pressure[n - back];
      }
    });
  }
}

namespace {

// Semi-Lagrangian advection of the faces normal to axis A: out = old_A at (face - v dt / h),
// with v at the face from its own component and the four nearest faces of each other one.
template <int A>
void advectFaces(const Grid3<double>* old[3], Grid3<double>& out, const Grid3<double>& fixed, const int cells[3],
                 double dtOverH) {
  const Grid3Geometry& fg = out.geometry();
  const Grid3<double>& own = *old[A];
  tbb::parallel_for(tbb::blocked_range<int>(0, fg.ny * fg.nz), [&](const tbb::blocked_range<int>& r) {
    for (int row = r.begin(); row != r.end(); ++row) {
      const int j = row % fg.ny, k = row / fg.ny;
      for (int i = 0; i < fg.nx; ++i) {
        if (!std::isnan(fixed(i, j, k))) continue;
        const int idx[3] = {i, j, k};
        Vec3 vel(0.0);
        vel[A] = own(i, j, k);
        for (int b = 0; b < 3; ++b) {
          if (b == A) continue;
          int lo[3] = {i, j, k}, hi[3] = {i, j, k};
          lo[A] = std::max(idx[A] - 1, 0);         // the cell before the face
          hi[A] = std::min(idx[A], cells[A] - 1);  // the cell after it
          const Grid3<double>& o = *old[b];
          const double lo0 = o(lo[0], lo[1], lo[2]), hi0 = o(hi[0], hi[1], hi[2]);
          ++lo[b];
          ++hi[b];
          vel[b] = 0.25 * (lo0 + o(lo[0], lo[1], lo[2]) + hi0 + o(hi[0], hi[1], hi[2]));
        }
        const Vec3 from = Vec3(i, j, k) - vel * dtOverH;
        out(i, j, k) = trilinear(own, from.x, from.y, from.z);
      }
    }
  });
}

}  // namespace

void StableFluids::advect() {
  oldU_ = u_;  // copies into buffers of the same size: no allocation after the first step
  oldV_ = v_;
  oldW_ = w_;
  const Grid3<double>* old[3] = {&oldU_, &oldV_, &oldW_};
  const int cells[3] = {params_.grid.nx, params_.grid.ny, params_.grid.nz};
  const double dtOverH = dt_ / params_.grid.voxelSize;
  advectFaces<0>(old, u_, fixedU_, cells, dtOverH);
  advectFaces<1>(old, v_, fixedV_, cells, dtOverH);
  advectFaces<2>(old, w_, fixedW_, cells, dtOverH);
}

void StableFluids::step() {
  advect();
  // Warm start: in a quasi-steady flow each step's advection leaves about the same divergence,
  // so the previous step's pressure is a close first guess.
  solvePressure(params_.pressureIterations, params_.stepTolerance, stepPressure_);
}

Grid3<Vec3> StableFluids::run() {
  project(params_.pressureIterations);
  for (int s = 0; s < params_.steps; ++s) step();
  project(params_.finalPressureIterations);
  return velocityGrid();
}

Grid3<Vec3> StableFluids::velocityGrid() const {
  const Grid3Geometry& g = params_.grid;
  Grid3<Vec3> out(g, Vec3(0.0));
  tbb::parallel_for(tbb::blocked_range<int>(0, g.ny * g.nz), [&](const tbb::blocked_range<int>& r) {
    for (int row = r.begin(); row != r.end(); ++row) {
      const int j = row % g.ny, k = row / g.ny;
      for (int i = 0; i < g.nx; ++i)
        if (!solid_(i, j, k))
          out(i, j, k) = Vec3(0.5 * (u_(i, j, k) + u_(i + 1, j, k)), 0.5 * (v_(i, j, k) + v_(i, j + 1, k)),
                              0.5 * (w_(i, j, k) + w_(i, j, k + 1)));
    }
  });
  return out;
}

Grid3<Vec3> solveStableFluids(const StableFluidsParams& params, const std::function<bool(const Vec3&)>& solid) {
  StableFluids solver(params, solid);
  return solver.run();
}

}  // namespace Atoll::flow
