#include "atoll/ecosystem/Ecosystem.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "EnvironmentSampling.h"
#include "atoll/core/Error.h"
#include "atoll/ecosystem/HeightModifiers.h"
#include "atoll/ecosystem/Variables.h"
#include "atoll/flow/Kelvinlets.h"

namespace Atoll::ecosystem {
namespace {

using detail::SampledVariables;

void checkHeights(const Grid<float>& h) {
  const GridGeometry& g = h.geometry();
  if (g.nx < 2 || g.ny < 2 || h.size() != g.count())
    throw InputError("heights", "needs at least 2 x 2 samples, got " + std::to_string(g.nx) + " x " + std::to_string(g.ny));
  if (!(std::isfinite(g.cellSize.x) && std::isfinite(g.cellSize.y) && g.cellSize.x > 0.0 && g.cellSize.y > 0.0))
    throw InputError("heights.cell_size",
                     "must be positive and finite, got (" + valueText(g.cellSize.x) + ", " + valueText(g.cellSize.y) + ")");
  if (!isFinite(g.origin)) throw InputError("heights.origin", "must be finite");
  for (std::size_t k = 0; k < h.size(); ++k) {
    if (!std::isfinite(h.values()[k]))
      throw InputError("heights", "sample " + std::to_string(k) + " is " + valueText(h.values()[k]) + ", not finite");
  }
}

void checkSettings(const EcosystemSettings& s, const GridGeometry& g) {
  if (!(std::isfinite(s.iterationTime) && s.iterationTime > 0.0))
    throw InputError("iteration_time", "must be a positive number of seconds, got " + valueText(s.iterationTime));
  if (s.spawnsPerType < 0 || s.spawnsPerType > 1000)
    throw InputError("spawns_per_type", "must be in [0, 1000], got " + std::to_string(s.spawnsPerType));
  if (s.stableFittingSteps < 1) throw InputError("stable_fitting_steps", "must be at least 1");
  if (s.mask.size() != 0) {
    if (s.mask.nx() != g.nx || s.mask.ny() != g.ny)
      throw InputError("mask", "must have the environment's " + std::to_string(g.nx) + " x " + std::to_string(g.ny) +
                                   " samples, got " + std::to_string(s.mask.nx()) + " x " + std::to_string(s.mask.ny()));
    for (double v : s.mask.values()) {
      if (!(v >= 0.0 && v <= 1.0)) throw InputError("mask", "values must be in [0, 1], got " + valueText(v));
    }
  }
  if (!std::isfinite(s.surfaceTemperature))
    throw InputError("surface_temperature", "must be finite [°C], got " + valueText(s.surfaceTemperature));
  if (!(std::isfinite(s.temperatureLapse) && s.temperatureLapse >= 0.0))
    throw InputError("temperature_lapse", "must be a finite number >= 0 [°C/m], got " + valueText(s.temperatureLapse));
  if (!(std::isfinite(s.startTime) && s.startTime >= 0.0))
    throw InputError("start_time", "must be a finite number of seconds >= 0, got " + valueText(s.startTime));
  for (std::size_t k = 0; k < s.events.size(); ++k)
    within("events[" + std::to_string(k) + "]", [&] { validateEvent(s.events[k]); });
}

void checkSkeleton(const CompiledDefinitions& defs, int type, const Skeleton& s) {
  if (type < 0 || type >= static_cast<int>(defs.definitions.types.size()))
    throw InputError("type", "no object type " + std::to_string(type));
  const ObjectTypeDefinition& t = defs.definitions.types[static_cast<std::size_t>(type)];
  if (s.kind != t.skeleton)
    throw InputError("skeleton",
                     "'" + t.name + "' has a " + skeletonName(t.skeleton) + " skeleton, got a " + skeletonName(s.kind));
  if (!isWellFormed(s)) throw InputError("skeleton", "needs finite, distinct points, as many as its kind needs");
  if (s.kind == SkeletonKind::Region && selfIntersects(s)) throw InputError("skeleton", "the region's outline crosses itself");
}

// Where an object's fitness is measured: its skeleton's points, and a region's centre.
std::vector<Vec2> evaluationPoints(const Skeleton& s) {
  std::vector<Vec2> points = s.points;
  if (s.kind == SkeletonKind::Region) points.push_back(centre(s));
  return points;
}

double mean(const std::vector<double>& v) {
  double sum = 0.0;
  for (double x : v) sum += x;
  return v.empty() ? 0.0 : sum / double(v.size());
}

// The expression over every sample of the grid.
Grid<double> evaluateOnGrid(const Expression& e, const SampledVariables& vars, const GridGeometry& g, double waterLevel,
                            double time) {
  Grid<double> out(g);
  e.evaluate(vars.bind(waterLevel, time, 0.0), out.size(), out.data());
  return out;
}

// distance_T, direction_T, inside_T of the object's own type at `points`, without the object
// itself (an object is not its own neighbour).
void ownTypeWithout(SampledVariables& at, const std::vector<Vec2>& points, const std::vector<EnvironmentalObject>& objects,
                    std::size_t self, std::size_t typeIndex, double far) {
  const int type = objects[self].type;
  for (std::size_t k = 0; k < points.size(); ++k) {
    double best = far;
    Vec2 towards{};
    bool inside = false;
    for (std::size_t o = 0; o < objects.size(); ++o) {
      if (o == self || objects[o].type != type) continue;
      const Skeleton& s = objects[o].skeleton;
      if (contains(s, points[k])) {
        inside = true;
        best = 0.0;
        towards = {};
        continue;
      }
      const ClosestPoint c = closestPoint(s, points[k]);
      if (c.distance < best) {
        best = c.distance;
        towards = c.distance > 0.0 ? (c.point - points[k]) * (1.0 / c.distance) : Vec2{};
      }
    }
    at.typeDistance[typeIndex][k] = best;
    at.typeDirection[typeIndex][k] = {towards.x, towards.y, 0.0};
    at.typeInside[typeIndex][k] = inside ? 1.0 : 0.0;
  }
}

// Fits a new skeleton of type t from `seed` on Γ.
Skeleton fitNew(const ObjectTypeDefinition& t, Vec2 seed, const FieldSampler& gamma, const FitSettings& fit) {
  if (t.skeleton == SkeletonKind::Point) {
    Vec2 p = seed;
    fitPoint(p, gamma, fit);
    return {SkeletonKind::Point, {p}};
  }
  if (t.skeleton == SkeletonKind::Curve) {
    // The first shape must lie inside the grid without points piled on its border: a segment
    // longer than the grid starts shorter (the length term then pulls it to its target), and
    // one that sticks out is slid back in along itself.
    const Vec2 lo = gamma.lower(), hi = gamma.upper();
    const double room = 0.9 * std::min(hi.x - lo.x, hi.y - lo.y);
    Skeleton c = initialCurve(seed, contourDirection(gamma, seed), std::min(t.targetSize, room), std::max(2, fit.samples));
    Vec2 shift{};
    for (const Vec2& p : c.points) {
      const Vec2 q = gamma.clamp(p);
      if (std::abs(q.x - p.x) > std::abs(shift.x)) shift.x = q.x - p.x;
      if (std::abs(q.y - p.y) > std::abs(shift.y)) shift.y = q.y - p.y;
    }
    for (Vec2& p : c.points) p = gamma.clamp(p + shift);
    fitCurve(c, gamma, t.targetSize, fit);
    return c;
  }
  Skeleton r = initialRegion(seed, t.targetSize, std::max(3, fit.samples));
  for (Vec2& p : r.points) p = gamma.clamp(p);
  if (!isWellFormed(r) || selfIntersects(r)) r = initialRegion(seed, t.targetSize, std::max(3, fit.samples));
  fitRegion(r, gamma, t.targetSize, fit);
  return r;
}

// The smallest distance between two skeletons' points and outlines [m] (0 when one lies inside
// the other's region).
double separation(const Skeleton& a, const Skeleton& b) {
  double d = std::numeric_limits<double>::infinity();
  for (const Vec2& p : a.points) d = std::min(d, contains(b, p) ? 0.0 : closestPoint(b, p).distance);
  for (const Vec2& p : b.points) d = std::min(d, contains(a, p) ? 0.0 : closestPoint(a, p).distance);
  return d;
}

// The bounding box of a skeleton's points, and the gap between two boxes [m] (0 when they
// overlap): separation() is never below the gap, whose points and closest points lie in the boxes.
struct Box {
  Vec2 lo, hi;
};

Box boxOf(const Skeleton& s) {
  Box b{s.points.front(), s.points.front()};
  for (const Vec2& p : s.points) {
    b.lo = {std::min(b.lo.x, p.x), std::min(b.lo.y, p.y)};
    b.hi = {std::max(b.hi.x, p.x), std::max(b.hi.y, p.y)};
  }
  return b;
}

double boxGap(const Box& a, const Box& b) {
  const double dx = std::max({0.0, b.lo.x - a.hi.x, a.lo.x - b.hi.x});
  const double dy = std::max({0.0, b.lo.y - a.hi.y, a.lo.y - b.hi.y});
  return std::sqrt(dx * dx + dy * dy);
}

// Refits an existing object's skeleton on Γ with `steps` fitting steps.
void refit(const ObjectTypeDefinition& t, Skeleton& s, const FieldSampler& gamma, FitSettings fit, int steps) {
  fit.iterations = steps;
  if (s.kind == SkeletonKind::Point) {
    fitPoint(s.points.front(), gamma, fit);
  } else if (s.kind == SkeletonKind::Curve) {
    fitCurve(s, gamma, t.targetSize, fit);
  } else {
    fitRegion(s, gamma, t.targetSize, fit);
  }
}

// How far a new object of type t must seed from the skeletons of its own type [m].
double spacing(const ObjectTypeDefinition& t, double cell) {
  if (t.skeleton == SkeletonKind::Point) return std::max(2.0 * t.targetSize, cell);
  return std::max(t.exchangeRadius, cell);
}

// γ(age): the object's growth, from 0 when it appears to 1 at full size.
double growth(const ObjectTypeDefinition& t, double age) { return t.growthTime > 0.0 ? std::min(1.0, age / t.growthTime) : 1.0; }

}  // namespace

Ecosystem::Ecosystem(CompiledDefinitions definitions, Grid<float> heights, double waterLevel, EcosystemSettings settings)
    : defs_(std::move(definitions)), settings_(std::move(settings)) {
  checkHeights(heights);
  if (!std::isfinite(waterLevel)) throw InputError("water_level", "must be finite, got " + valueText(waterLevel));
  checkSettings(settings_, heights.geometry());
  initialWaterLevel_ = waterLevel;
  initialHeights_ = std::move(heights);
  const std::size_t materialCount = defs_.definitions.materials.size(), typeCount = defs_.types.size();
  fieldRead_.assign(typeCount, 0);
  fitnessReads_.assign(typeCount * typeCount, 0);
  fittingReads_.assign(typeCount * typeCount, 0);
  const std::size_t firstField = typeDistanceVariable(materialCount, 0);
  for (std::size_t u = 0; u < typeCount; ++u) {
    for (std::size_t v : defs_.types[u].fitness.usedVariables()) {
      if (v >= firstField) fitnessReads_[u * typeCount + (v - firstField) / 3] = fieldRead_[(v - firstField) / 3] = 1;
    }
    for (std::size_t v : defs_.types[u].fitting.usedVariables()) {
      if (v >= firstField) fittingReads_[u * typeCount + (v - firstField) / 3] = fieldRead_[(v - firstField) / 3] = 1;
    }
  }
  env_.time = settings_.startTime;
  applyEventsNow();
  for (std::size_t m = 0; m < defs_.definitions.materials.size(); ++m)
    env_.materials.emplace_back(initialHeights_.geometry(), 0.0);
  groundSources_.resize(defs_.definitions.materials.size());
  IterationReport unused;
  updateEnvironment(unused);
}

void Ecosystem::setWaterLevel(double waterLevel) {
  if (!std::isfinite(waterLevel)) throw InputError("water_level", "must be finite, got " + valueText(waterLevel));
  initialWaterLevel_ = waterLevel;
}

void Ecosystem::addEvent(GeomorphicEvent event) {
  within("events[" + std::to_string(settings_.events.size()) + "]", [&] { validateEvent(event); });
  settings_.events.push_back(event);
}

// The events at env_.time on L0, H0, W*_user and T0; true when the water level, base heights or
// user currents changed (the heights and currents computed from them are then out of date).
bool Ecosystem::applyEventsNow() {
  EventEffects e = applyEvents(settings_.events, env_.time, initialWaterLevel_, settings_.surfaceTemperature, initialHeights_,
                               initialUserCurrents_);
  const bool changed = e.waterLevel != env_.waterLevel || e.baseHeights.size() != env_.baseHeights.size() ||
                       e.baseHeights.values() != env_.baseHeights.values() || e.userCurrents.size() != env_.userCurrents.size() ||
                       e.userCurrents.values() != env_.userCurrents.values();
  env_.waterLevel = e.waterLevel;
  env_.temperature = e.temperature;
  env_.baseHeights = std::move(e.baseHeights);
  env_.userCurrents = std::move(e.userCurrents);
  return changed;
}

void Ecosystem::setUserCurrents(Grid<Vec2> currents) {
  const GridGeometry& g = env_.heights.geometry();
  if (currents.size() != 0 && (currents.nx() != g.nx || currents.ny() != g.ny))
    throw InputError("currents",
                     "must have the environment's " + std::to_string(g.nx) + " x " + std::to_string(g.ny) + " samples");
  for (const Vec2& v : currents.values()) {
    if (!isFinite(v)) throw InputError("currents", "must be finite");
  }
  initialUserCurrents_ = std::move(currents);
}

void Ecosystem::setTerrain(Grid<float> heights) {
  checkHeights(heights);
  const GridGeometry &g = heights.geometry(), &e = initialHeights_.geometry();
  if (g.nx != e.nx || g.ny != e.ny || g.cellSize.x != e.cellSize.x || g.cellSize.y != e.cellSize.y || g.origin.x != e.origin.x ||
      g.origin.y != e.origin.y)
    throw InputError("heights", "must lie on the environment's grid (" + std::to_string(e.nx) + " x " + std::to_string(e.ny) +
                                    " samples, same origin and spacing)");
  initialHeights_ = std::move(heights);
}

void Ecosystem::setGroundSource(int material, Grid<double> rate) {
  if (material < 0 || material >= static_cast<int>(groundSources_.size()))
    throw InputError("ground_sources", "no material " + std::to_string(material));
  const GridGeometry& e = initialHeights_.geometry();
  if (rate.size() != 0 && (rate.nx() != e.nx || rate.ny() != e.ny))
    throw InputError("ground_sources", "must have the environment's " + std::to_string(e.nx) + " x " + std::to_string(e.ny) +
                                           " samples, got " + std::to_string(rate.nx()) + " x " + std::to_string(rate.ny()));
  for (double v : rate.values()) {
    if (!(std::isfinite(v) && v >= 0.0))
      throw InputError("ground_sources", "rates must be finite and >= 0 [amount/(m^2 s)], got " + valueText(v));
  }
  groundSources_[static_cast<std::size_t>(material)] = std::move(rate);
}

std::uint64_t Ecosystem::addObject(int type, Skeleton skeleton, bool forced, double age) {
  checkSkeleton(defs_, type, skeleton);
  if (!(std::isfinite(age) && age >= 0.0))
    throw InputError("age", "must be a finite number of seconds >= 0, got " + valueText(age));
  EnvironmentalObject o;
  o.age = age;
  o.id = nextId_++;
  o.type = type;
  o.skeleton = std::move(skeleton);
  o.forced = forced;
  objects_.push_back(std::move(o));
  fields_.clear();
  return objects_.back().id;
}

bool Ecosystem::removeObject(std::uint64_t id) {
  const auto it = std::find_if(objects_.begin(), objects_.end(), [&](const EnvironmentalObject& o) { return o.id == id; });
  if (it == objects_.end()) return false;
  objects_.erase(it);
  fields_.clear();
  return true;
}

bool Ecosystem::reshapeObject(std::uint64_t id, Skeleton skeleton) {
  const auto it = std::find_if(objects_.begin(), objects_.end(), [&](const EnvironmentalObject& o) { return o.id == id; });
  if (it == objects_.end()) return false;
  checkSkeleton(defs_, it->type, skeleton);
  it->skeleton = std::move(skeleton);
  fields_.clear();
  return true;
}

Grid<double> Ecosystem::fitnessMap(int type) const {
  if (type < 0 || type >= static_cast<int>(defs_.types.size()))
    throw InputError("type", "no object type " + std::to_string(type));
  const GridGeometry& g = env_.heights.geometry();
  const SampledVariables vars = detail::sampleGrid(env_, detail::typeFields(g, fieldRead_, objects_), settings_.temperatureLapse);
  return evaluateOnGrid(defs_.types[static_cast<std::size_t>(type)].fitness, vars, g, env_.waterLevel, env_.time);
}

IterationReport Ecosystem::iterate(JobControl* job) {
  // The iteration works on copies of the objects and restores the environment when it fails:
  // cancelled, it leaves the ecosystem as it was.
  const Environment before = env_;
  try {
    return iterateOn(job);
  } catch (...) {
    env_ = before;
    throw;
  }
}

IterationReport Ecosystem::iterateOn(JobControl* job) {
  // 0. The events at this time: the environment they make, before anything is sampled.
  if (applyEventsNow()) updateHeightsAndCurrents();
  std::vector<EnvironmentalObject> objects = objects_;
  const std::vector<ObjectTypeDefinition>& types = defs_.definitions.types;
  const std::size_t typeCount = types.size(), materialCount = defs_.definitions.materials.size();
  const GridGeometry& g = env_.heights.geometry();
  const double cell = std::min(g.cellSize.x, g.cellSize.y);
  const double far = noObjectDistance(g);
  IterationReport report;
  auto checkpoint = [&](double progress) {
    if (job && job->cancelled()) throw Cancelled();
    reportProgress(job, progress);
  };
  checkpoint(0.0);

  // The fields the last iteration ended with, unless the objects were edited since. Taken, not
  // copied: an iteration that fails leaves none, and the next one computes them.
  std::vector<SkeletonField> fields =
      fields_.size() == typeCount ? std::move(fields_) : detail::typeFields(g, fieldRead_, objects);
  fields_.clear();
  SampledVariables grid = detail::sampleGrid(env_, fields, settings_.temperatureLapse);
  std::vector<std::optional<FieldSampler>> gamma(typeCount);
  auto gammaOf = [&](std::size_t t) -> const FieldSampler& {
    if (!gamma[t])
      gamma[t].emplace(detail::finiteField(evaluateOnGrid(defs_.types[t].fitting, grid, g, env_.waterLevel, env_.time)));
    return *gamma[t];
  };

  // 2. Every object already there: does it still fit? Its fitness at its skeleton, its age.
  std::vector<char> dies(objects.size(), 0);
  for (std::size_t o = 0; o < objects.size(); ++o) {
    EnvironmentalObject& obj = objects[o];
    const std::size_t t = static_cast<std::size_t>(obj.type);
    const std::vector<Vec2> points = evaluationPoints(obj.skeleton);
    SampledVariables at = detail::sampleAt(grid, g, points);
    if (fitnessReads_[t * typeCount + t]) ownTypeWithout(at, points, objects, o, t, far);
    std::vector<double> values(points.size());
    defs_.types[t].fitness.evaluate(at.bind(env_.waterLevel, env_.time, obj.age), values.size(), values.data());
    obj.fitness = mean(values);
    dies[o] = !obj.forced && !(obj.fitness >= types[t].survivalThreshold);
  }
  checkpoint(0.2);
  std::vector<char> changed(typeCount, 0);  // types whose skeletons died or moved
  std::vector<EnvironmentalObject> kept;
  for (std::size_t o = 0; o < objects.size(); ++o) {
    if (dies[o]) {
      ++report.died;
      changed[static_cast<std::size_t>(objects[o].type)] = 1;
    } else {
      kept.push_back(std::move(objects[o]));
    }
  }
  objects = std::move(kept);
  std::vector<std::vector<Vec2>> before(objects.size());
  for (std::size_t o = 0; o < objects.size(); ++o) before[o] = objects[o].skeleton.points;
  for (EnvironmentalObject& obj : objects) {
    if (!obj.forced) gammaOf(static_cast<std::size_t>(obj.type));
  }
  // Refit the survivors (the artist's forced objects keep their shape), fewer steps the older.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, objects.size(), 1), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t o = r.begin(); o != r.end(); ++o) {
      EnvironmentalObject& obj = objects[o];
      if (obj.forced) continue;
      const std::size_t t = static_cast<std::size_t>(obj.type);
      const int steps = std::max(settings_.stableFittingSteps, settings_.fitting.iterations / (1 + obj.iterations));
      try {
        refit(types[t], obj.skeleton, *gamma[t], settings_.fitting, steps);
      } catch (const InputError&) {
        obj.skeleton.points = before[o];  // a shape the fitting cannot work on keeps its place
      }
    }
  });
  // Refits run side by side: one that climbed onto an object of its type refitted before it (in
  // order) goes back to where it was.
  std::vector<Box> boxes(objects.size());
  for (std::size_t o = 0; o < objects.size(); ++o) boxes[o] = boxOf(objects[o].skeleton);
  for (std::size_t o = 0; o < objects.size(); ++o) {
    EnvironmentalObject& obj = objects[o];
    if (obj.forced || obj.skeleton.points == before[o]) continue;
    const double apart = spacing(types[static_cast<std::size_t>(obj.type)], cell);
    for (std::size_t e = 0; e < o; ++e) {
      if (objects[e].type != obj.type || !(boxGap(boxes[e], boxes[o]) < apart * (1.0 + 1e-9))) continue;
      if (separation(objects[e].skeleton, obj.skeleton) < apart) {
        obj.skeleton.points = before[o];
        boxes[o] = boxOf(obj.skeleton);
        break;
      }
    }
  }
  for (std::size_t o = 0; o < objects.size(); ++o) {
    if (objects[o].skeleton.points != before[o]) changed[static_cast<std::size_t>(objects[o].type)] = 1;
  }
  // Type t's objects changed: its distance, direction and inside fields follow (when an
  // expression reads them), and so does every Γ that reads them; nothing else sampled has changed
  // since the start of the iteration.
  auto refreshType = [&](std::size_t t) {
    if (!fieldRead_[t]) return;  // no expression reads it
    for (std::size_t u = 0; u < typeCount; ++u) {
      if (fittingReads_[u * typeCount + t]) gamma[u].reset();
    }
    std::vector<const Skeleton*> own;
    for (const EnvironmentalObject& o : objects) {
      if (o.type == static_cast<int>(t)) own.push_back(&o.skeleton);
    }
    fields[t] = skeletonField(g, own);
    detail::sampleTypeField(grid, t, fields[t]);
  };
  for (std::size_t t = 0; t < typeCount; ++t) {
    if (changed[t]) refreshType(t);
  }
  checkpoint(0.4);

  // 3. Spawning: each type at its best place, away from its own objects. A seed whose fitted
  // skeleton ends up on one of the type's objects (the fitting climbed to the same maximum) or
  // no longer fits is set aside, and the next best seed is tried, a few times at most.
  // The seeds a type tries one after the other are known in advance until one of them gives an
  // object (which changes the type's distance field): they are fitted side by side, then judged
  // in order exactly as one after the other; the fits after a seed that gave an object are thrown
  // away. The same objects for any thread count.
  const std::size_t lanes = static_cast<std::size_t>(std::max(1, tbb::this_task_arena::max_concurrency()));
  for (std::size_t t = 0; t < typeCount; ++t) {
    const ObjectTypeDefinition& type = types[t];
    const double apart = spacing(type, cell);
    std::vector<char> setAside(g.count(), 0);
    // The samples within `apart` of an object of the type, or inside one: no seed there.
    std::vector<char> occupied(g.count(), 0);
    for (const EnvironmentalObject& o : objects) {
      if (o.type == static_cast<int>(t)) markNear(occupied, g, o.skeleton, apart);
    }
    std::optional<Grid<double>> omega;
    const int attempts = 4 * settings_.spawnsPerType + 4;
    // Every sample within `apart` of sample k, and k itself, into `aside`.
    auto putAside = [&](std::vector<char>& aside, std::size_t k) {
      const Vec2 seed = g.position(static_cast<int>(k % g.nx), static_cast<int>(k / g.nx));
      const int reachX = static_cast<int>(std::ceil(apart / g.cellSize.x)),
                reachY = static_cast<int>(std::ceil(apart / g.cellSize.y));
      const int si = static_cast<int>(k % g.nx), sj = static_cast<int>(k / g.nx);
      for (int j = std::max(0, sj - reachY); j <= std::min(g.ny - 1, sj + reachY); ++j) {
        for (int i = std::max(0, si - reachX); i <= std::min(g.nx - 1, si + reachX); ++i) {
          if (Atoll::length(g.position(i, j) - seed) <= apart) aside[static_cast<std::size_t>(j) * g.nx + i] = 1;
        }
      }
      aside[k] = 1;
    };
    // The best sample of ω × mask away from the type's objects and from `aside`; none below the
    // survival threshold.
    auto bestSeed = [&](const std::vector<char>& aside) -> std::optional<std::size_t> {
      std::size_t best = omega->size();
      double bestValue = -std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < omega->size(); ++k) {
        const double w = omega->values()[k] * (settings_.mask.size() ? settings_.mask.values()[k] : 1.0);
        if (!(w > bestValue) || !std::isfinite(w) || aside[k] || occupied[k]) continue;
        best = k;
        bestValue = w;
      }
      if (best == omega->size() || !(bestValue >= type.survivalThreshold)) return std::nullopt;
      return best;
    };
    bool exhausted = false;
    for (int made = 0, tries = 0; made < settings_.spawnsPerType && tries < attempts && !exhausted;) {
      if (!omega) {
        omega = evaluateOnGrid(defs_.types[t].fitness, grid, g, env_.waterLevel, env_.time);
        if (!gamma[t] && type.fitting.empty()) {  // Γ is ω: the same values
          try {
            gamma[t].emplace(detail::finiteField(*omega));
          } catch (const InputError&) {  // gammaOf() says so below
          }
        }
      }
      // The next seeds, as failures would set them aside one after the other.
      std::vector<std::size_t> seeds;
      std::vector<char> ahead = setAside;
      while (seeds.size() < lanes && tries + static_cast<int>(seeds.size()) < attempts) {
        const std::optional<std::size_t> k = bestSeed(ahead);
        if (!k) break;
        seeds.push_back(*k);
        putAside(ahead, *k);
      }
      if (seeds.size() < lanes && tries + static_cast<int>(seeds.size()) < attempts) exhausted = true;  // no seed after these
      if (seeds.empty()) break;
      const FieldSampler* gammaT = nullptr;
      try {
        gammaT = &gammaOf(t);
      } catch (const InputError&) {  // no Γ to fit on: every seed fails
      }
      std::vector<std::optional<Skeleton>> fitted(seeds.size());
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, gammaT ? seeds.size() : 0, 1),
                        [&](const tbb::blocked_range<std::size_t>& r) {
                          for (std::size_t c = r.begin(); c != r.end(); ++c) {
                            const Vec2 seed = g.position(static_cast<int>(seeds[c] % g.nx), static_cast<int>(seeds[c] / g.nx));
                            try {
                              fitted[c] = fitNew(type, seed, *gammaT, settings_.fitting);
                            } catch (const InputError&) {  // a seed the fitting cannot start from: the next one
                            }
                          }
                        });
      for (std::size_t c = 0; c < seeds.size(); ++c) {
        ++tries;
        if (!fitted[c] || !isWellFormed(*fitted[c]) || (fitted[c]->kind == SkeletonKind::Region && selfIntersects(*fitted[c]))) {
          putAside(setAside, seeds[c]);
          continue;
        }
        EnvironmentalObject obj;
        obj.id = 0;  // numbered when the iteration is kept
        obj.type = static_cast<int>(t);
        obj.skeleton = std::move(*fitted[c]);
        objects.push_back(std::move(obj));
        const std::vector<Vec2> points = evaluationPoints(objects.back().skeleton);
        SampledVariables at = detail::sampleAt(grid, g, points);
        ownTypeWithout(at, points, objects, objects.size() - 1, t, far);
        const double nearest = *std::min_element(at.typeDistance[t].begin(), at.typeDistance[t].end());
        std::vector<double> values(points.size());
        defs_.types[t].fitness.evaluate(at.bind(env_.waterLevel, env_.time, 0.0), values.size(), values.data());
        objects.back().fitness = mean(values);
        if (nearest < apart || !(objects.back().fitness >= type.survivalThreshold)) {
          objects.pop_back();
          putAside(setAside, seeds[c]);
          continue;
        }
        ++made;
        ++report.spawned;
        markNear(occupied, g, objects.back().skeleton, apart);
        refreshType(t);  // for its next spawn and for the types after it
        if (fitnessReads_[t * typeCount + t]) omega.reset();
        exhausted = false;  // the field changed: seeds are chosen again
        break;
      }
    }
    checkpoint(0.4 + 0.3 * double(t + 1) / double(std::max<std::size_t>(1, typeCount)));
  }
  (void)materialCount;

  // 4-5. The environment follows the objects; time passes.
  std::swap(objects, objects_);
  try {
    updateEnvironment(report);
    checkpoint(1.0);
  } catch (...) {
    std::swap(objects, objects_);  // iterate() restores the environment
    throw;
  }
  for (EnvironmentalObject& o : objects_) {
    if (o.id == 0) {
      o.id = nextId_++;
    } else {
      o.age += settings_.iterationTime;
      ++o.iterations;
    }
  }
  env_.time += settings_.iterationTime;
  report.alive = static_cast<int>(objects_.size());
  fields_ = std::move(fields);
  return report;
}

void Ecosystem::updateEnvironment(IterationReport& report) {
  updateHeightsAndCurrents();
  updateMaterials(report);
}

// H and W from H0, L, W_user and the objects.
void Ecosystem::updateHeightsAndCurrents() {
  const std::vector<ObjectTypeDefinition>& types = defs_.definitions.types;
  const GridGeometry& g = env_.baseHeights.geometry();
  // Heights (eq. 3.9).
  std::vector<std::pair<const Skeleton*, CoarseHeight>> shaped;
  for (const EnvironmentalObject& o : objects_) {
    const CoarseHeight& h = types[static_cast<std::size_t>(o.type)].heightFunction;
    if (h.shape != CoarseShape::None) shaped.emplace_back(&o.skeleton, h);
  }
  env_.heights = modifiedHeights(env_.baseHeights, env_.waterLevel, shaped);

  // Currents: W_user + W_simulation + W_objects (§3.5.3).
  Grid<Vec2> w(g, Vec2{});
  if (env_.userCurrents.size() == g.count()) w = env_.userCurrents;
  if (settings_.simulateCurrents) {
    // The simulation depends on H and L only: most iterations change neither where it matters.
    if (simulatedCurrents_.size() != g.count() || simulatedLevel_ != env_.waterLevel ||
        simulatedHeights_.values() != env_.heights.values()) {
      flow::TerrainWindParams params = settings_.currentSimulation;
      params.referenceHeight = env_.waterLevel;
      const flow::TerrainWindFlow simulated(env_.heights, params);
      simulatedCurrents_ = Grid<Vec2>(g);
      for (int j = 0; j < g.ny; ++j) {
        for (int i = 0; i < g.nx; ++i) simulatedCurrents_(i, j) = simulated.windAt(i, j);
      }
      simulatedHeights_ = env_.heights;
      simulatedLevel_ = env_.waterLevel;
    }
    for (std::size_t k = 0; k < w.size(); ++k) w.values()[k] += simulatedCurrents_.values()[k];
  }
  std::vector<flow::PointKelvinlet> points;
  std::vector<flow::CurveKelvinlet> curves;
  for (const EnvironmentalObject& o : objects_) {
    const CurrentModifier& c = types[static_cast<std::size_t>(o.type)].currents;
    if (c.effect == CurrentEffect::None) continue;
    const flow::KelvinletKind kind = c.effect == CurrentEffect::Scale ? flow::KelvinletKind::Scale : flow::KelvinletKind::Grab;
    const double strength = c.strength * growth(types[static_cast<std::size_t>(o.type)], o.age);
    if (o.skeleton.kind == SkeletonKind::Point) {
      const Vec2 p = o.skeleton.points.front();
      flow::PointKelvinlet k;
      k.centre = {p.x, p.y, 0.0};
      k.kind = kind;
      k.radius = c.radius;
      k.strength = strength;
      const Vec2 a = settings_.currentSimulation.prevailingWind;  // a point diverts the current along its way
      k.direction = Atoll::length(a) > 0.0 ? Vec3(a.x, a.y, 0.0) : Vec3(1.0, 0.0, 0.0);
      points.push_back(k);
    } else {
      flow::CurveKelvinlet k;
      for (const Vec2& p : o.skeleton.points) k.polyline.emplace_back(p.x, p.y, 0.0);
      if (o.skeleton.kind == SkeletonKind::Region) k.polyline.push_back(k.polyline.front());
      k.kind = kind;
      k.radius = c.radius;
      k.strength = strength;
      curves.push_back(std::move(k));
    }
  }
  if (!points.empty() || !curves.empty()) {
    // Each Kelvinlet is cut off where it falls below 1 % of its peak speed (KelvinletFlow):
    // objects change the currents around them, not across the whole island.
    constexpr double kCutoff = 0.01;
    const flow::KelvinletFlow objectsFlow(points, curves, kCutoff);
    tbb::parallel_for(tbb::blocked_range<int>(0, g.ny), [&](const tbb::blocked_range<int>& r) {
      for (int j = r.begin(); j != r.end(); ++j) {
        for (int i = 0; i < g.nx; ++i) {
          const Vec2 p = g.position(i, j);
          const Vec3 v = objectsFlow.velocity(Vec3(p.x, p.y, 0.0));
          w(i, j) += Vec2{v.x, v.y};
        }
      }
    });
  }
  env_.currents = std::move(w);
}

void Ecosystem::updateMaterials(IterationReport& report) {
  const std::vector<ObjectTypeDefinition>& types = defs_.definitions.types;
  const GridGeometry& g = env_.baseHeights.geometry();

  // Materials (§3.5.1): deposition and absorption around the skeletons, then eq. 3.7 to its
  // steady state, from the previous state.
  report.materials.clear();
  for (std::size_t m = 0; m < defs_.definitions.materials.size(); ++m) {
    const MaterialDefinition& material = defs_.definitions.materials[m];
    Grid<double> source(g, 0.0);
    if (groundSources_[m].size() == source.size())
      std::copy(groundSources_[m].values().begin(), groundSources_[m].values().end(), source.values().begin());
    for (const EnvironmentalObject& o : objects_) {
      const ObjectTypeDefinition& t = types[static_cast<std::size_t>(o.type)];
      const double gamma = growth(t, o.age);
      double rate = 0.0;
      for (const MaterialRate& d : t.deposition) {
        if (d.material == material.name) rate += d.rate;
      }
      for (const MaterialRate& a : t.absorption) {
        if (a.material == material.name) rate -= a.rate;
      }
      if (rate != 0.0 && gamma > 0.0) addDepositionWeights(source, o.skeleton, t.exchangeRadius, gamma * rate);
    }
    const MaterialProperties props = transportProperties(material);
    const Grid<Vec2> warp = materialWarp(env_.heights, &env_.currents, props);
    report.materials.push_back(transportToSteadyState(env_.materials[m], source, warp, props, settings_.transport));
  }
}

}  // namespace Atoll::ecosystem
