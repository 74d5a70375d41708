#include "atoll/erosion/Erosion.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <string>

#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"
#include "atoll/core/Random.h"
#include "atoll/erosion/ParticlePhysics.h"

namespace Atoll::erosion {
namespace {

// One contact's exchange with the ground; applied to the terrain after the iteration.
struct Change {
  Vec3 center;
  double radius;
  double detached;
  double deposited;
};

struct ParticleOutcome {
  std::vector<Change> changes;
  std::vector<Vec3> path;
  double suspended = 0.0;
  double lost = 0.0;
  std::uint64_t steps = 0;
  std::uint64_t contacts = 0;
  bool skipped = false;
};

void check(bool ok, const std::string& field, double value, const char* rule) {
  if (!ok || !std::isfinite(value)) throw InputError(field, std::string("must be ") + rule + ", got " + valueText(value));
}

bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Traces one particle from its emission until it settles, leaves, or runs out of steps.
// Reads the terrain only; the changes it would make are returned.
ParticleOutcome trace(const terrain::ErodibleTerrain& ground, const ErosionParams& P, const Emission& start, double radius,
                      const FlowField* airFlow, const FlowField* waterFlow, bool record) {
  const ParticleParams& pp = P.particle;
  ParticleOutcome out;
  const double volume = ground.contactVolume(radius);
  const double capacity = pp.capacityFactor * volume;  // C_max as a volume [m^3]
  double load = pp.initialLoad * capacity;
  const Box3 box = ground.bounds();
  const double dt = P.timeStep;
  const double standOff = 1e-3 * radius + 1e-6;  // leave the ground by this much after a contact

  Vec3 p = start.position;
  Vec3 v = start.velocity;  // the particle's own velocity, integrated from eq. 5.7
  if (record) out.path.push_back(p);
  int bounces = 0;
  bool settled = false;
  for (int step = 0; step < P.maxSteps; ++step) {
    ++out.steps;
    const bool underwater = p.z < P.waterLevel;
    const Medium& medium = underwater ? P.water : P.air;
    const FlowField* flow = underwater ? waterFlow : airFlow;
    const double az = buoyantAcceleration(P.gravity, pp.density, medium.density);
    const Vec3 acceleration = Vec3(0.0, 0.0, az) - v * medium.drag;
    const double ws = settlingVelocity(P.gravity, pp.grainRadius, pp.density, medium.density, medium.viscosity,
                                       hinderedSettling(load, capacity));
    Vec3 drift(0.0, 0.0, ws);  // eq. 5.10: w_s + alpha v_fluid
    if (flow) drift += flow->velocity(p) * pp.flowCoupling;
    // Velocity Verlet (constant acceleration over the step).
    const Vec3 next = p + (v + drift) * dt + acceleration * (0.5 * dt * dt);
    const Vec3 vNext = v + acceleration * dt;
    if (!box.contains(next)) {
      out.lost = load;
      if (record) out.path.push_back(next);
      return out;
    }
    const auto hit = ground.intersect(p, next);
    if (!hit) {
      p = next;
      v = vNext;
      if (record) out.path.push_back(p);
      continue;
    }
    ++out.contacts;
    const Vec3 impact = vNext + drift;  // velocity relative to the (still) ground
    const double speed = glm::length(impact);
    // Detachment (eq. 5.3-5.5), limited by what the particle can still carry and by the matter
    // in its (half-)sphere.
    const double tau = shearStress(speed, radius, pp.shearExponent);
    const double epsilon = erosionRate(pp.erosionFactor, tau, pp.criticalShear, ground.hardness(hit->point));
    // The terrain is frozen during the iteration: discount what this particle already took nearby.
    double available = ground.matterNear(hit->point, radius, hit->normal);
    // (its recent contacts only: a particle moves on, older ones are far behind)
    const std::size_t recent = out.changes.size() > 32 ? out.changes.size() - 32 : 0;
    for (std::size_t k = recent; k < out.changes.size(); ++k) {
      const Change& c = out.changes[k];
      if (glm::length(c.center - hit->point) < radius + c.radius) available -= c.detached - c.deposited;
    }
    // epsilon is a rate (eq. 5.4): it acts on the (half-)sphere for the duration of the contact, one step.
    const double detached = std::clamp(epsilon * volume * dt, 0.0, std::max(0.0, std::min(capacity - load, available)));
    load += detached;
    // Deposition (eq. 5.6): the share of the load that settles grows with omega |w_s| against
    // the speed that keeps it in suspension.
    const double wsAfter = std::abs(settlingVelocity(P.gravity, pp.grainRadius, pp.density, medium.density, medium.viscosity,
                                                     hinderedSettling(load, capacity)));
    const double share = std::min(1.0, pp.depositionFactor * wsAfter / (wsAfter + speed + 1e-12));
    const double deposited = load * share;
    load -= deposited;
    if (detached > 0.0 || deposited > 0.0) out.changes.push_back({hit->point, radius, detached, deposited});
    // Bounce (coefficient of restitution) and step back out of the ground.
    v = bounce(vNext, hit->normal, pp.restitution);
    p = hit->point + hit->normal * standOff;
    if (record) out.path.push_back(p);
    ++bounces;
    if (bounces >= P.maxBounces || glm::length(v + drift) < P.restSpeed) {
      settled = true;
      break;
    }
  }
  if (settled && P.depositOnSettle) {
    if (load > 0.0) out.changes.push_back({p, radius, 0.0, load});  // the rest settles where it stops
  } else {
    out.suspended = load;
  }
  return out;
}

// Applies `changes` (in particle order) to the terrain; applied[c] receives what change c did.
// Where the terrain allows it (finite changeReach), the ground is cut into tiles at least one
// reach long along each such axis, coloured with 3 colours per tiled axis (tile index mod 3):
// tiles of one colour lie at least two reaches apart, so their changes touch disjoint data and
// are applied concurrently, each tile in particle order, colour after colour. The result
// depends on the tiling only, never on the thread count.
void applyChanges(terrain::ErodibleTerrain& ground, const std::vector<const Change*>& changes, std::vector<double>& applied) {
  if (changes.empty()) return;
  double maxRadius = 0.0;
  for (const Change* c : changes) maxRadius = std::max(maxRadius, c->radius);
  const Vec3 reach = ground.changeReach(maxRadius);
  const Box3 box = ground.bounds();
  constexpr int kMaxTiles = 64;  // per axis
  int n[3];
  for (int axis = 0; axis < 3; ++axis) {
    const double extent = box.max[axis] - box.min[axis], r = reach[axis];
    n[axis] = std::isfinite(r) && r > 0.0 && std::isfinite(extent)
                  ? std::clamp(static_cast<int>(std::min(extent / r, double(kMaxTiles))), 1, kMaxTiles)
                  : 1;
    if (n[axis] < 3) n[axis] = 1;  // fewer than three tiles cannot be coloured apart
  }
  auto apply = [&](std::uint32_t c) {
    const Change& ch = *changes[c];
    applied[c] = ground.applyChange(ch.center, ch.radius, ch.deposited - ch.detached);
  };
  if (n[0] * n[1] * n[2] == 1) {  // nothing to share out: one at a time, in particle order
    for (std::size_t c = 0; c < changes.size(); ++c) apply(static_cast<std::uint32_t>(c));
    return;
  }
  auto tileOf = [&](const Vec3& p, int axis) {
    const double f = (p[axis] - box.min[axis]) / (box.max[axis] - box.min[axis]) * n[axis];
    return std::isfinite(f) ? std::clamp(static_cast<int>(std::floor(std::clamp(f, -1.0, double(n[axis])))), 0, n[axis] - 1) : 0;
  };
  std::vector<std::vector<std::uint32_t>> tiles(static_cast<std::size_t>(n[0] * n[1] * n[2]));
  for (std::size_t c = 0; c < changes.size(); ++c) {
    const Vec3& p = changes[c]->center;
    const int t = (tileOf(p, 2) * n[1] + tileOf(p, 1)) * n[0] + tileOf(p, 0);
    tiles[static_cast<std::size_t>(t)].push_back(static_cast<std::uint32_t>(c));
  }
  for (int colour = 0; colour < 27; ++colour) {
    const int ci = colour % 3, cj = (colour / 3) % 3, ck = colour / 9;
    if ((ci && n[0] == 1) || (cj && n[1] == 1) || (ck && n[2] == 1)) continue;
    std::vector<const std::vector<std::uint32_t>*> batch;
    for (int k = ck; k < n[2]; k += 3) {
      for (int j = cj; j < n[1]; j += 3) {
        for (int i = ci; i < n[0]; i += 3) {
          const auto& t = tiles[static_cast<std::size_t>((k * n[1] + j) * n[0] + i)];
          if (!t.empty()) batch.push_back(&t);
        }
      }
    }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, batch.size(), 1), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t b = r.begin(); b != r.end(); ++b) {
        for (std::uint32_t c : *batch[b]) apply(c);
      }
    });
  }
}

}  // namespace

void validateErosionParams(const ErosionParams& P) {
  const ParticleParams& pp = P.particle;
  check(pp.radius > 0.0 && pp.radius < 1e6, "erosion.particle.radius", pp.radius, "positive (metres)");
  check(pp.radiusMax >= 0.0 && pp.radiusMax < 1e6, "erosion.particle.radius_max", pp.radiusMax, "0 or a radius in metres");
  check(pp.density > 0.0 && pp.density <= 1e5, "erosion.particle.density", pp.density, "in (0, 1e5] kg/m^3");
  check(pp.grainRadius > 0.0 && pp.grainRadius <= 1e3, "erosion.particle.grain_radius", pp.grainRadius, "in (0, 1000] m");
  check(pp.capacityFactor >= 0.0 && pp.capacityFactor <= 1e6, "erosion.particle.capacity", pp.capacityFactor, "in [0, 1e6]");
  check(pp.initialLoad >= 0.0 && pp.initialLoad <= 1.0, "erosion.particle.initial_load", pp.initialLoad, "in [0, 1]");
  check(pp.restitution >= 0.0 && pp.restitution <= 1.0, "erosion.particle.restitution", pp.restitution, "in [0, 1]");
  check(pp.erosionFactor >= 0.0 && pp.erosionFactor <= 1e6, "erosion.particle.erosion", pp.erosionFactor, "in [0, 1e6]");
  check(pp.depositionFactor >= 0.0 && pp.depositionFactor <= 1e6, "erosion.particle.deposition", pp.depositionFactor,
        "in [0, 1e6]");
  check(pp.criticalShear >= 0.0 && pp.criticalShear <= 1e9, "erosion.particle.critical_shear", pp.criticalShear, "in [0, 1e9]");
  check(pp.shearExponent >= 0.0 && pp.shearExponent <= 1.0, "erosion.particle.shear_exponent", pp.shearExponent, "in [0, 1]");
  check(pp.flowCoupling >= 0.0 && pp.flowCoupling <= 1.0, "erosion.particle.flow_coupling", pp.flowCoupling, "in [0, 1]");
  for (const auto& [name, m] : {std::pair<const char*, const Medium&>{"air", P.air}, {"water", P.water}}) {
    const std::string f = std::string("erosion.") + name;
    check(m.density > 0.0 && m.density <= 1e5, f + ".density", m.density, "in (0, 1e5] kg/m^3");
    check(m.viscosity > 0.0 && m.viscosity <= 1e6, f + ".viscosity", m.viscosity, "in (0, 1e6] Pa s");
    check(m.drag >= 0.0 && m.drag <= 1e6, f + ".drag", m.drag, "in [0, 1e6] 1/s");
  }
  check(P.gravity >= 0.0 && P.gravity <= 1e4, "erosion.gravity", P.gravity, "in [0, 1e4] m/s^2");
  check(std::abs(P.waterLevel) <= limits::kWorldExtent, "erosion.water_level", P.waterLevel,
        "within ±1e7 m (the world's extent)");
  // 0 particles or 0 iterations: the terrain as built, not eroded (a control run).
  check(P.particlesPerIteration >= 0 && P.particlesPerIteration <= limits::kMaxParticlesPerIteration, "erosion.particles",
        P.particlesPerIteration, "in [0, 1e6] per iteration");
  check(P.iterations >= 0 && P.iterations <= limits::kMaxIterations, "erosion.iterations", P.iterations, "in [0, 1e4]");
  check(double(P.particlesPerIteration) * P.iterations <= limits::kMaxParticles, "erosion.particles",
        double(P.particlesPerIteration) * P.iterations, "at most 1e7 particles in one run (particles x iterations)");
  check(P.timeStep > 0.0 && P.timeStep <= 100.0, "erosion.time_step", P.timeStep, "in (0, 100] seconds");
  check(P.maxSteps >= 1 && P.maxSteps <= limits::kMaxParticleSteps, "erosion.max_steps", P.maxSteps, "in [1, 1e5]");
  check(P.maxBounces >= 1 && P.maxBounces <= limits::kMaxParticleSteps, "erosion.max_bounces", P.maxBounces, "in [1, 1e5]");
  check(P.restSpeed >= 0.0 && P.restSpeed <= 1e5, "erosion.rest_speed", P.restSpeed, "in [0, 1e5] m/s");
  check(P.recordTrajectories >= 0 && P.recordTrajectories <= 100000, "erosion.record_trajectories", P.recordTrajectories,
        "in [0, 1e5]");
}

ErosionReport erode(terrain::ErodibleTerrain& ground, const ErosionParams& P, const Emitter& emitter, const FlowField* airFlow,
                    const FlowField* waterFlow, JobControl* job, const std::function<void(int iteration)>& beforeIteration) {
  validateErosionParams(P);
  ErosionReport report;
  report.volumeBefore = ground.matterVolume();
  const ParticleParams& pp = P.particle;
  const int n = P.particlesPerIteration;
  std::vector<ParticleOutcome> outcomes(static_cast<std::size_t>(n));
  std::vector<const Change*> changes;
  std::vector<double> applied;
  for (int iteration = 0; iteration < P.iterations; ++iteration) {
    reportProgress(job, double(iteration) / std::max(1, P.iterations));
    if (beforeIteration) beforeIteration(iteration);
    std::atomic<bool> stop{false};
    tbb::parallel_for(tbb::blocked_range<int>(0, n, 32), [&](const tbb::blocked_range<int>& range) {
      if (stop.load(std::memory_order_relaxed)) return;
      if (job && job->cancelled()) {
        stop = true;
        return;
      }
      for (int i = range.begin(); i != range.end(); ++i) {
        ParticleOutcome& out = outcomes[static_cast<std::size_t>(i)];
        const Emission e = emitter.emit(ground, P.seed, iteration, i);
        if (!finite(e.position) || !finite(e.velocity) || ground.inside(e.position)) {
          out = ParticleOutcome{};
          out.skipped = true;
          continue;
        }
        RandomStream random(P.seed ^ 0x5eed0fe1051011ULL, static_cast<std::uint64_t>(iteration), static_cast<std::uint64_t>(i));
        const double radius = pp.radiusMax > pp.radius ? random.uniform(pp.radius, pp.radiusMax) : pp.radius;
        out = trace(ground, P, e, radius, airFlow, waterFlow, i < P.recordTrajectories);
      }
    });
    if (stop.load() || (job && job->cancelled())) throw Cancelled();
    // The bookkeeping in particle order, then the terrain changes in a fixed tiled order:
    // the same terrain whatever the thread count.
    changes.clear();
    for (ParticleOutcome& out : outcomes) {
      if (out.skipped) {
        ++report.skippedEmissions;
        continue;
      }
      ++report.particles;
      report.steps += out.steps;
      report.contacts += out.contacts;
      report.suspended += out.suspended;
      report.lost += out.lost;
      for (const Change& c : out.changes) {
        report.detached += c.detached;
        report.deposited += c.deposited;
        changes.push_back(&c);
      }
      if (!out.path.empty()) report.trajectories.push_back(std::move(out.path));
    }
    applied.assign(changes.size(), 0.0);
    applyChanges(ground, changes, applied);
    ground.changesApplied();
    for (std::size_t c = 0; c < changes.size(); ++c) {
      report.notApplied += (changes[c]->deposited - changes[c]->detached) - applied[c];
    }
  }
  report.volumeAfter = ground.matterVolume();
  reportProgress(job, 1.0);
  return report;
}

}  // namespace Atoll::erosion
