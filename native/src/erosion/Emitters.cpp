#include "atoll/erosion/Emitters.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "atoll/core/Error.h"
#include "atoll/core/Random.h"

namespace Atoll::erosion {
namespace {

// One salt per emitter kind, so its draws differ from the particle's RandomStream(seed, ...).
constexpr std::uint64_t kRainSalt = 0x7261696e656d6974ULL;
constexpr std::uint64_t kSourceSalt = 0x736f75726365656dULL;
constexpr std::uint64_t kCoastSalt = 0x636f617374656d69ULL;
constexpr std::uint64_t kSurfaceSalt = 0x7375726661636565ULL;
constexpr std::uint64_t kStrokeSalt = 0x7374726f6b65656dULL;

bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
std::string str(double v) { return std::to_string(v); }

RandomStream streamFor(std::uint64_t salt, std::uint64_t seed, int iteration, int index) {
  return RandomStream(seed ^ salt, static_cast<std::uint64_t>(static_cast<std::int64_t>(iteration)),
                      static_cast<std::uint64_t>(static_cast<std::int64_t>(index)));
}

void checkArea(const AreaXY& a, const std::string& field) {
  if (!isFinite(a.min) || !isFinite(a.max)) throw InputError(field, "must be finite");
  if (!(a.min.x < a.max.x && a.min.y < a.max.y)) throw InputError(field, "min must be below max on both axes");
}

void checkTries(int tries, const std::string& field) {
  if (tries < 1) throw InputError(field, "must be >= 1, got " + std::to_string(tries));
}

void checkVelocity(const Vec3& v, const std::string& field) {
  if (!finite(v)) throw InputError(field, "must be finite");
}

void checkNonNegative(double v, const std::string& field) {
  if (!(v >= 0.0) || !std::isfinite(v)) throw InputError(field, "must be >= 0 and finite, got " + str(v));
}

void checkPositive(double v, const std::string& field) {
  if (!(v > 0.0) || !std::isfinite(v)) throw InputError(field, "must be positive and finite, got " + str(v));
}

AreaXY areaOr(const std::optional<AreaXY>& area, const Box3& bounds) {
  return area ? *area : AreaXY{{bounds.min.x, bounds.min.y}, {bounds.max.x, bounds.max.y}};
}

Vec2 uniformIn(const AreaXY& a, RandomStream& rng) {
  const double x = rng.uniform(a.min.x, a.max.x);
  const double y = rng.uniform(a.min.y, a.max.y);
  return {x, y};
}

// Uniform in the ball of radius r (no rejection: three draws).
Vec3 uniformInBall(double r, RandomStream& rng) {
  const double rho = r * std::cbrt(rng.uniform());
  const double cosTheta = rng.uniform(-1.0, 1.0);
  const double phi = rng.uniform(0.0, 2.0 * std::numbers::pi);
  const double sinTheta = std::sqrt(std::max(0.0, 1.0 - cosTheta * cosTheta));
  return Vec3(rho * sinTheta * std::cos(phi), rho * sinTheta * std::sin(phi), rho * cosTheta);
}

bool validPosition(const GroundQuery& terrain, const Box3& bounds, const Vec3& p) {
  return bounds.contains(p) && !terrain.inside(p);
}

// Cell of mask sample (i, j) clipped to the area; empty when they do not overlap.
bool maskCell(const Grid<float>& mask, const AreaXY& area, std::size_t n, AreaXY& cell) {
  const GridGeometry& g = mask.geometry();
  const int i = static_cast<int>(n % static_cast<std::size_t>(g.nx)), j = static_cast<int>(n / static_cast<std::size_t>(g.nx));
  const Vec2 c = g.position(i, j);
  cell.min = {std::max(c.x - 0.5 * g.cellSize.x, area.min.x), std::max(c.y - 0.5 * g.cellSize.y, area.min.y)};
  cell.max = {std::min(c.x + 0.5 * g.cellSize.x, area.max.x), std::min(c.y + 0.5 * g.cellSize.y, area.max.y)};
  return cell.min.x < cell.max.x && cell.min.y < cell.max.y;
}

}  // namespace

Emission invalidEmission() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  return Emission{Vec3(nan), Vec3(0.0)};
}

bool isValidEmission(const Emission& e) { return finite(e.position); }

// ---------------------------------------------------------------------------------------------
// RainEmitter

RainEmitter::RainEmitter(RainEmitterParams params) : params_(std::move(params)) {
  checkArea(params_.area, "area");
  if (params_.altitude && !std::isfinite(*params_.altitude))
    throw InputError("altitude", "must be finite, got " + str(*params_.altitude));
  checkVelocity(params_.initialVelocity, "velocity");
  checkTries(params_.maxTries, "max_tries");
  if (!params_.mask) return;

  const Grid<float>& mask = *params_.mask;
  const GridGeometry& g = mask.geometry();
  if (g.nx < 1 || g.ny < 1 || mask.size() == 0) throw InputError("mask", "is empty");
  if (mask.size() != g.count()) throw InputError("mask", "sample count does not match nx * ny");
  if (!(g.cellSize.x > 0.0) || !(g.cellSize.y > 0.0) || !std::isfinite(g.cellSize.x) || !std::isfinite(g.cellSize.y))
    throw InputError("mask.cell_size", "must be positive and finite");
  if (!isFinite(g.origin)) throw InputError("mask.origin", "must be finite");
  cdf_.resize(mask.size());
  double total = 0.0;
  for (std::size_t n = 0; n < mask.size(); ++n) {
    const float w = mask.values()[n];
    if (!(w >= 0.0f) || !std::isfinite(w)) throw InputError("mask", "weights must be >= 0 and finite");
    AreaXY cell;
    if (w > 0.0f && maskCell(mask, params_.area, n, cell))
      total += double(w) * (cell.max.x - cell.min.x) * (cell.max.y - cell.min.y);
    cdf_[n] = total;
  }
  if (!(total > 0.0)) throw InputError("mask", "has no positive weight over the area");
}

Emission RainEmitter::emit(const GroundQuery& terrain, std::uint64_t seed, int iteration, int index) const {
  RandomStream rng = streamFor(kRainSalt, seed, iteration, index);
  const Box3 bounds = terrain.bounds();
  const double z = params_.altitude ? *params_.altitude : bounds.max.z;
  for (int t = 0; t < params_.maxTries; ++t) {
    Vec2 xy;
    if (cdf_.empty()) {
      xy = uniformIn(params_.area, rng);
    } else {
      const double u = rng.uniform() * cdf_.back();
      // First cell whose cumulative weight exceeds u: a cell of zero weight is never chosen.
      const std::size_t n = static_cast<std::size_t>(std::upper_bound(cdf_.begin(), cdf_.end(), u) - cdf_.begin());
      AreaXY cell;
      maskCell(*params_.mask, params_.area, std::min(n, cdf_.size() - 1), cell);
      xy = uniformIn(cell, rng);
    }
    const Vec3 p(xy.x, xy.y, z);
    if (validPosition(terrain, bounds, p)) return {p, params_.initialVelocity};
  }
  return invalidEmission();
}

// ---------------------------------------------------------------------------------------------
// SourceEmitter

SourceEmitter::SourceEmitter(SourceEmitterParams params) : params_(params) {
  if (!finite(params_.position)) throw InputError("position", "must be finite");
  checkNonNegative(params_.jitterRadius, "jitter");
  checkVelocity(params_.initialVelocity, "velocity");
  checkTries(params_.maxTries, "max_tries");
}

Emission SourceEmitter::emit(const GroundQuery& terrain, std::uint64_t seed, int iteration, int index) const {
  RandomStream rng = streamFor(kSourceSalt, seed, iteration, index);
  const Box3 bounds = terrain.bounds();
  for (int t = 0; t < params_.maxTries; ++t) {
    const Vec3 p = params_.position + uniformInBall(params_.jitterRadius, rng);
    if (validPosition(terrain, bounds, p)) return {p, params_.initialVelocity};
  }
  return invalidEmission();
}

// ---------------------------------------------------------------------------------------------
// CoastEmitter

CoastEmitter::CoastEmitter(CoastEmitterParams params) : params_(params) {
  if (params_.area) checkArea(*params_.area, "area");
  if (!std::isfinite(params_.waterLevel)) throw InputError("water_level", "must be finite, got " + str(params_.waterLevel));
  checkPositive(params_.band, "band");
  checkPositive(params_.depth, "depth");
  checkNonNegative(params_.speed, "speed");
  if (params_.velocity) checkVelocity(*params_.velocity, "velocity");
  if (params_.probeDirections < 4)
    throw InputError("probeDirections", "must be >= 4, got " + std::to_string(params_.probeDirections));
  if (params_.probeSteps < 1) throw InputError("probeSteps", "must be >= 1, got " + std::to_string(params_.probeSteps));
  checkTries(params_.maxTries, "max_tries");
}

Emission CoastEmitter::emit(const GroundQuery& terrain, std::uint64_t seed, int iteration, int index) const {
  RandomStream rng = streamFor(kCoastSalt, seed, iteration, index);
  const Box3 bounds = terrain.bounds();
  const AreaXY area = areaOr(params_.area, bounds);
  const double top = params_.waterLevel, bottom = params_.waterLevel - params_.depth;
  for (int t = 0; t < params_.maxTries; ++t) {
    const Vec2 xy = uniformIn(area, rng);
    const double z = rng.uniform(bottom, top);  // in [L - depth, L): below the water level
    const double rotation = rng.uniform(0.0, 2.0 * std::numbers::pi / params_.probeDirections);
    const Vec3 p(xy.x, xy.y, z);
    if (!validPosition(terrain, bounds, p)) continue;
    // Nearest ground probe: rings of growing radius, every direction of a ring.
    for (int s = 1; s <= params_.probeSteps; ++s) {
      // Strictly inside the band: the last ring sits at band (1 - 1e-9).
      const double r = params_.band * (s == params_.probeSteps ? 1.0 - 1e-9 : double(s) / params_.probeSteps);
      // The shore direction is the mean of the directions of this ring that hit the ground
      // (the first hit alone where they cancel, e.g. midway across a channel).
      Vec3 sum(0.0), first(0.0);
      for (int d = 0; d < params_.probeDirections; ++d) {
        const double angle = rotation + 2.0 * std::numbers::pi * d / params_.probeDirections;
        const Vec3 dir(std::cos(angle), std::sin(angle), 0.0);
        if (!terrain.inside(p + dir * r)) continue;
        if (sum == Vec3(0.0)) first = dir;
        sum += dir;
      }
      if (first == Vec3(0.0)) continue;
      const double n = glm::length(sum);
      const Vec3 shore = n > 1e-6 ? sum / n : first;
      return {p, params_.velocity ? *params_.velocity : shore * params_.speed};
    }
  }
  return invalidEmission();
}

// ---------------------------------------------------------------------------------------------
// SurfaceEmitter

SurfaceEmitter::SurfaceEmitter(SurfaceEmitterParams params) : params_(params) {
  if (params_.area) checkArea(*params_.area, "area");
  checkPositive(params_.offset, "offset");
  if (!std::isfinite(params_.normalSpeed)) throw InputError("normal_speed", "must be finite, got " + str(params_.normalSpeed));
  checkVelocity(params_.initialVelocity, "velocity");
  checkTries(params_.maxTries, "max_tries");
}

Emission SurfaceEmitter::emit(const GroundQuery& terrain, std::uint64_t seed, int iteration, int index) const {
  RandomStream rng = streamFor(kSurfaceSalt, seed, iteration, index);
  const Box3 bounds = terrain.bounds();
  const AreaXY area = areaOr(params_.area, bounds);
  for (int t = 0; t < params_.maxTries; ++t) {
    const Vec2 xy = uniformIn(area, rng);
    const Vec3 from(xy.x, xy.y, bounds.max.z), to(xy.x, xy.y, bounds.min.z);
    if (terrain.inside(from)) continue;
    const std::optional<GroundHit> hit = terrain.intersect(from, to);
    if (!hit) continue;
    const Vec3 p = hit->point + hit->normal * params_.offset;
    if (!validPosition(terrain, bounds, p)) continue;
    return {p, params_.initialVelocity + hit->normal * params_.normalSpeed};
  }
  return invalidEmission();
}

// ---------------------------------------------------------------------------------------------
// StrokeEmitter

StrokeEmitter::StrokeEmitter(StrokeEmitterParams params) : params_(std::move(params)) {
  std::vector<Vec3> pts;
  for (const Vec3& p : params_.points) {
    if (!finite(p)) throw InputError("points", "contains a non-finite point");
    if (pts.empty() || glm::length(p - pts.back()) > 0.0) pts.push_back(p);
  }
  if (pts.size() < 2) throw InputError("points", "needs at least two distinct points");
  params_.points = std::move(pts);
  checkNonNegative(params_.jitterRadius, "jitter");
  if (!std::isfinite(params_.tangentSpeed)) throw InputError("tangent_speed", "must be finite, got " + str(params_.tangentSpeed));
  checkVelocity(params_.initialVelocity, "velocity");
  checkTries(params_.maxTries, "max_tries");
  arc_.assign(params_.points.size(), 0.0);
  for (std::size_t k = 1; k < params_.points.size(); ++k)
    arc_[k] = arc_[k - 1] + glm::length(params_.points[k] - params_.points[k - 1]);
}

Emission StrokeEmitter::emit(const GroundQuery& terrain, std::uint64_t seed, int iteration, int index) const {
  RandomStream rng = streamFor(kStrokeSalt, seed, iteration, index);
  const Box3 bounds = terrain.bounds();
  for (int t = 0; t < params_.maxTries; ++t) {
    const double s = rng.uniform() * arc_.back();
    const std::size_t k =
        std::min(static_cast<std::size_t>(std::upper_bound(arc_.begin(), arc_.end(), s) - arc_.begin()), arc_.size() - 1) - 1;
    const Vec3 a = params_.points[k], b = params_.points[k + 1];
    const double span = arc_[k + 1] - arc_[k];
    const Vec3 tangent = (b - a) / span;
    const Vec3 p = a + tangent * (s - arc_[k]) + uniformInBall(params_.jitterRadius, rng);
    if (validPosition(terrain, bounds, p)) return {p, params_.initialVelocity + tangent * params_.tangentSpeed};
  }
  return invalidEmission();
}

}  // namespace Atoll::erosion
