#include "atoll/erosion/Erosion.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"
#include "atoll/core/Random.h"
#include "atoll/erosion/ParticlePhysics.h"

namespace Atoll::erosion {
namespace {

// A change of the ground: matter added (volume > 0) or removed (< 0) in a ball.
struct Change {
  Vec3 center;
  double radius;
  double volume;
};

// One ground contact of a particle, as traced against the terrain frozen at the start of the
// iteration: what it asks to detach, and the share of its load that then settles.
struct Contact {
  Vec3 point;
  double detach;
  double share;
};

// How a particle's trace ended.
enum class End { Settled, Suspended, Lost };

struct ParticleOutcome {
  std::vector<Contact> contacts;  // in time order
  std::vector<Vec3> path;
  Vec3 restPoint{0.0};  // where a settled particle lays down what it still carries
  double radius = 0.0;
  double initialLoad = 0.0;  // sediment at emission [m^3]
  End end = End::Suspended;
  std::uint64_t steps = 0;
  std::uint64_t contactCount = 0;
  bool skipped = false;
};

void check(bool ok, const std::string& field, double value, const char* rule) {
  if (!ok || !std::isfinite(value)) throw InputError(field, std::string("must be ") + rule + ", got " + valueText(value));
}

bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// The particle's per-medium constants, computed once per trace.
struct MediumMotion {
  double buoyant;  // eq. 5.7 over the mass [m/s^2 along Z]
  double stokes;   // eq. 5.9 without f(C) [m/s along Z]
  const Medium* medium;
  const FlowField* flow;
};

// A particle on the ground is at rest when its speed along the ground is below rest_speed and
// it no longer leaves the ground faster than one step of its own weight sends it back: the
// settling speed w_s (which always pushes it into the ground) is not part of the test.
// `u`: its velocity after the bounce, carried by the fluid; `pull`: its weight's acceleration
// along the normal [m/s^2].
bool atRest(const Vec3& u, const Vec3& normal, double pull, const ErosionParams& P) {
  const double un = glm::dot(u, normal);
  const Vec3 along = u - normal * un;
  if (glm::dot(along, along) >= P.restSpeed * P.restSpeed) return false;
  return std::abs(un) <= (1.0 + P.particle.restitution) * pull * P.timeStep + P.restSpeed;
}

// Traces one particle from its emission until it settles, leaves, or its lifetime ends. Reads
// the terrain only: the contacts it would make are returned, and applied after the iteration
// with what the terrain actually gives (reconcile()).
ParticleOutcome trace(const terrain::ErodibleTerrain& ground, const ErosionParams& P, const Emission& start, double radius,
                      const FlowField* airFlow, const FlowField* waterFlow, bool record) {
  const ParticleParams& pp = P.particle;
  ParticleOutcome out;
  out.radius = radius;
  const double volume = ground.contactVolume(radius);
  const double capacity = pp.capacityFactor * volume;  // C_max as a volume [m^3]
  double load = pp.initialLoad * capacity;
  out.initialLoad = load;
  const Box3 box = ground.bounds();
  const double dt = P.timeStep;
  const double standOff = 1e-3 * radius + 1e-6;  // leave the ground by this much after a contact
  const double reach2 = 4.0 * radius * radius;   // contacts closer than 2R share matter
  auto motionIn = [&](const Medium& m, const FlowField* flow) {
    return MediumMotion{buoyantAcceleration(P.gravity, pp.density, m.density),
                        settlingVelocity(P.gravity, pp.grainRadius, pp.density, m.density, m.viscosity, 1.0), &m, flow};
  };
  const MediumMotion inAir = motionIn(P.air, airFlow), inWater = motionIn(P.water, waterFlow);

  Vec3 p = start.position;
  Vec3 v = start.velocity;  // the particle's own velocity, integrated from eq. 5.7
  if (record) out.path.push_back(p);
  const int steps = stepLimit(P), maxContacts = contactLimit(P);
  int contacts = 0;
  long long lastContact = std::numeric_limits<int>::min();  // step of the previous contact
  for (int step = 0; step < steps; ++step) {
    ++out.steps;
    const MediumMotion& m = p.z < P.waterLevel ? inWater : inAir;
    const Vec3 acceleration = Vec3(0.0, 0.0, m.buoyant) - v * m.medium->drag;
    const Vec3 carried = m.flow ? m.flow->velocity(p) * pp.flowCoupling : Vec3(0.0);           // alpha v_fluid (eq. 5.10)
    const Vec3 drift = carried + Vec3(0.0, 0.0, m.stokes * hinderedSettling(load, capacity));  // + w_s
    // Velocity Verlet (constant acceleration over the step).
    const Vec3 next = p + (v + drift) * dt + acceleration * (0.5 * dt * dt);
    const Vec3 vNext = v + acceleration * dt;
    if (!box.contains(next)) {
      out.end = End::Lost;
      if (record) out.path.push_back(next);
      return out;
    }
    const auto hit = ground.intersect(p, next);
    if (!hit) {
      p = next;
      v = vNext;
      if (record) out.path.push_back(p);
      // Adrift in still fluid with nothing pulling it down (as dense as the fluid): it stays
      // in suspension; tracing it further changes nothing.
      if (m.buoyant == 0.0 && glm::dot(v + drift, v + drift) < P.restSpeed * P.restSpeed) break;
      continue;
    }
    ++contacts;
    ++out.contactCount;
    const Vec3 impact = vNext + drift;  // velocity relative to the (still) ground
    const double speed = glm::length(impact);
    // Detachment (eq. 5.3-5.5): the rate epsilon acts on the (half-)sphere for as long as the
    // contact lasts, limited by what the particle can still carry and by the matter in its
    // (half-)sphere. A contact lasts since the previous one for a particle that slides or skims
    // along the ground, at most contact_time (an impact after a flight).
    const double duration = std::min(P.contactTime, (step - lastContact) * dt);
    lastContact = step;
    const double tau = shearStress(speed, radius, pp.shearExponent);
    const double epsilon = erosionRate(pp.erosionFactor, tau, pp.criticalShear, ground.hardness(hit->point));
    double detach = 0.0;
    if (epsilon > 0.0 && load < capacity) {
      // The terrain is frozen during the iteration: discount what this particle already took
      // nearby (its recent contacts: a particle moves on, older ones are far behind).
      double available = ground.matterNear(hit->point, radius, hit->normal);
      const std::size_t recent = out.contacts.size() > 32 ? out.contacts.size() - 32 : 0;
      for (std::size_t k = recent; k < out.contacts.size(); ++k) {
        const Vec3 e = out.contacts[k].point - hit->point;
        if (glm::dot(e, e) < reach2) available -= out.contacts[k].detach;
      }
      detach = std::clamp(epsilon * volume * duration, 0.0, std::max(0.0, std::min(capacity - load, available)));
    }
    load += detach;
    // Deposition (eq. 5.6): over contact_time, the share min(1, omega |w_s| / (|w_s| + |v|)) of
    // the load settles (more where settling is fast against the speed that keeps it in
    // suspension); over a shorter contact, the share that compounds to it.
    const double wsAfter = std::abs(m.stokes * hinderedSettling(load, capacity));
    const double perContactTime = std::min(1.0, pp.depositionFactor * wsAfter / (wsAfter + speed + 1e-12));
    const double share = duration == P.contactTime || perContactTime >= 1.0
                             ? perContactTime
                             : -std::expm1(std::log1p(-perContactTime) * (duration / P.contactTime));
    load -= load * share;
    if (detach > 0.0 || share > 0.0) out.contacts.push_back({hit->point, detach, share});
    // Bounce (coefficient of restitution), step back out of the ground, and go on along it for
    // the rest of the step: the part of the move the ground did not stop (without it a particle
    // sliding down a slope would creep, slower the shorter the step).
    v = bounce(vNext, hit->normal, pp.restitution);
    const Vec3 from = hit->point + hit->normal * standOff;
    const Vec3 rest = next - hit->point;
    const Vec3 to = from + (rest - hit->normal * glm::dot(rest, hit->normal));
    const auto blocked = box.contains(to) ? ground.intersect(from, to) : std::nullopt;
    p = !box.contains(to) ? from : blocked ? blocked->point + blocked->normal * standOff : to;
    if (record) out.path.push_back(p);
    if (contacts >= maxContacts || atRest(v + carried, hit->normal, std::abs(m.buoyant * hit->normal.z), P)) {
      out.end = End::Settled;
      out.restPoint = p;
      return out;
    }
  }
  // Its lifetime is over. On the ground (it touched it within the last contact_time) it settles
  // there, as water that soaks in or evaporates leaves its sediment; in the air or adrift in
  // the water its load stays in suspension.
  const bool onGround = (static_cast<long long>(out.steps) - 1 - lastContact) * dt <= P.contactTime;
  out.end = onGround ? End::Settled : End::Suspended;
  out.restPoint = p;
  return out;
}

// Applies `changes` (in particle order) to the terrain; applied[c] receives what change c did.
// Where the terrain allows it (finite changeReach), the ground is cut into tiles at least one
// reach long along each such axis, coloured with 3 colours per tiled axis (tile index mod 3):
// tiles of one colour lie at least two reaches apart, so their changes touch disjoint data and
// are applied concurrently, each tile in particle order, colour after colour. The result
// depends on the tiling only, never on the thread count.
void applyChanges(terrain::ErodibleTerrain& ground, const std::vector<Change>& changes, std::vector<double>& applied) {
  applied.assign(changes.size(), 0.0);
  if (changes.empty()) return;
  double maxRadius = 0.0;
  for (const Change& c : changes) maxRadius = std::max(maxRadius, c.radius);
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
    const Change& ch = changes[c];
    applied[c] = ground.applyChange(ch.center, ch.radius, ch.volume);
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
    const Vec3& p = changes[c].center;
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

// Buffers reused from one iteration to the next.
struct Scratch {
  std::vector<Change> detachments;
  std::vector<Change> deposits;
  std::vector<double> applied;
};

// Applies one iteration's traces to the terrain so that matter is conserved: every detachment
// first (on the terrain as it was at the start of the iteration, the state the particles were
// traced on), then each particle's deposits, computed from what it actually carries (what the
// terrain gave, not what it asked for), then those deposits. What the terrain has no room for
// stays in suspension. Everything in particle order: the same whatever the thread count.
void settleIteration(terrain::ErodibleTerrain& ground, std::vector<ParticleOutcome>& outcomes, bool depositOnSettle,
                     ErosionReport& report, Scratch& s) {
  s.detachments.clear();
  for (const ParticleOutcome& out : outcomes) {
    if (out.skipped) continue;
    for (const Contact& c : out.contacts) {
      if (c.detach > 0.0) s.detachments.push_back({c.point, out.radius, -c.detach});
    }
  }
  applyChanges(ground, s.detachments, s.applied);  // no queries until the deposits are in: one changesApplied()
  std::size_t d = 0;                               // next detachment of s.applied
  std::vector<Change>& deposits = s.deposits;
  deposits.clear();
  for (ParticleOutcome& out : outcomes) {
    if (out.skipped) {
      ++report.skippedEmissions;
      continue;
    }
    ++report.particles;
    report.steps += out.steps;
    report.contacts += out.contactCount;
    report.emitted += out.initialLoad;
    double load = out.initialLoad;
    for (const Contact& c : out.contacts) {
      if (c.detach > 0.0) {
        const double got = -s.applied[d++];  // what the terrain's samples moved by (rounding included)
        report.notApplied += c.detach - got;
        report.detached += got;
        load += got;
      }
      const double laid = load * c.share;
      if (laid > 0.0) {
        deposits.push_back({c.point, out.radius, laid});
        load -= laid;
      }
    }
    if (out.end == End::Settled && depositOnSettle) {
      if (load > 0.0) deposits.push_back({out.restPoint, out.radius, load});  // the rest settles where it stops
    } else if (out.end == End::Lost) {
      report.lost += load;
    } else {
      report.suspended += load;
    }
    if (!out.path.empty()) report.trajectories.push_back(std::move(out.path));
  }
  applyChanges(ground, deposits, s.applied);
  ground.changesApplied();
  for (std::size_t k = 0; k < deposits.size(); ++k) {
    const double laid = s.applied[k];
    report.deposited += laid;
    report.suspended += deposits[k].volume - laid;  // no room for it: it stays in the water
    report.notApplied += deposits[k].volume - laid;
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
  check(P.contactTime > 0.0 && P.contactTime <= 100.0, "erosion.contact_time", P.contactTime, "in (0, 100] seconds");
  check(P.lifetime > 0.0 && P.lifetime <= 1e7, "erosion.lifetime", P.lifetime, "in (0, 1e7] seconds");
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
  Scratch scratch;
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
    settleIteration(ground, outcomes, P.depositOnSettle, report, scratch);
  }
  report.volumeAfter = ground.matterVolume();
  reportProgress(job, 1.0);
  return report;
}

}  // namespace Atoll::erosion
