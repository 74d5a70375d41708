/// @file Emitters.cpp
/// @brief The emitter of an erosion section: rain, source, coast, surface or stroke.
#include "Readers.h"

#include <cmath>
#include <limits>

#include "atoll/core/Limits.h"
#include "atoll/core/Random.h"

namespace Atoll::io::erosion_section {

using namespace erosion;
using namespace flow;
using namespace json_fields;

// A source that stays at a height above the ground below it as the ground changes (a river
// spring, a crater): the height is looked up at every emission, from the current terrain.
class AboveGroundSource final : public Emitter {
 public:
  // aboveGround and jitter come checked, as the reader reads them (coordinateAt, lengthAt).
  AboveGroundSource(Vec2 xy, double aboveGround, double jitter, Vec3 velocity, double spread)
      : xy_(xy), above_(aboveGround), jitter_(jitter), velocity_(velocity), spread_(spread) {
    limits::requireRange(spread_, 0.0, 1e5, "erosion.emitter.spread");
  }
  Emission emit(const GroundQuery& g, std::uint64_t seed, int iteration, int index) const override {
    RandomStream r(seed, static_cast<std::uint64_t>(iteration), static_cast<std::uint64_t>(index) ^ 0xab0e9c0u);
    Vec3 offset(0.0);
    if (jitter_ > 0.0) {
      do offset = Vec3(r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-1, 1));
      while (glm::dot(offset, offset) > 1.0);
      offset *= jitter_;
    }
    const double x = xy_.x + offset.x, y = xy_.y + offset.y;
    Vec3 p(x, y, groundHeightAt(g, x, y) + above_ + std::abs(offset.z));
    if (g.inside(p) || !g.bounds().contains(p)) p = Vec3(std::numeric_limits<double>::quiet_NaN());
    // an eruption or a spring spreads its particles: a random horizontal velocity up to `spread`
    const double angle = r.uniform(0.0, 2.0 * 3.141592653589793), speed = spread_ * std::sqrt(r.uniform());
    return {p, velocity_ + Vec3(speed * std::cos(angle), speed * std::sin(angle), 0.0)};
  }

 private:
  Vec2 xy_;
  double above_, jitter_;
  Vec3 velocity_;
  double spread_;
};

// Rain over an area (eq. 5.1 particles from above), by default just above the highest ground.
std::unique_ptr<Emitter> rainEmitter(const json& e, const std::string& p, const terrain::ErodibleTerrain& g, const Box3& box,
                                     double waterLevel) {
  allowKeys(e, p, {"kind", "area", "altitude", "height_above_water", "velocity"});
  RainEmitterParams r;
  r.area = areaOf(e, p, box);
  ifPresent(e, "altitude", [&](const json& v) { r.altitude = coordinateAt(v, p + ".altitude"); });
  ifPresent(e, "height_above_water", [&](const json& v) {
    r.altitude = waterLevel + coordinateAt(v, p + ".height_above_water");
    limits::requireCoordinate(*r.altitude, p + ".height_above_water");
  });
  if (!r.altitude) {  // just above the highest ground: drops reach it in a few seconds
    double top = box.min.z;
    for (int j = 0; j < 32; ++j)
      for (int i = 0; i < 32; ++i)
        top = std::max(top, groundHeightAt(g, box.min.x + (i + 0.5) / 32 * (box.max.x - box.min.x),
                                           box.min.y + (j + 0.5) / 32 * (box.max.y - box.min.y)));
    r.altitude = std::min(box.max.z - 1e-6, top + 0.05 * (box.max.z - box.min.z) + 1.0);
  }
  ifPresent(e, "velocity", [&](const json& v) { r.initialVelocity = vec3(v, p + ".velocity"); });
  return within(p, [&] { return std::unique_ptr<Emitter>(std::make_unique<RainEmitter>(std::move(r))); });
}

// A spring or crater: a point on the ground, or one that stays above the ground as it changes.
std::unique_ptr<Emitter> sourceEmitter(const json& e, const std::string& p, const terrain::ErodibleTerrain& g) {
  allowKeys(e, p, {"kind", "position", "above_ground", "jitter", "velocity", "spread"});
  SourceEmitterParams s;
  if (!e.contains("position")) throw InputError(p + ".position", "is missing");
  const json& pos = e["position"];
  if (pos.is_array() && pos.size() == 2) {
    const Vec2 xy = point(pos, p + ".position");
    limits::requirePoint(xy, p + ".position");
    s.position = Vec3(xy.x, xy.y, groundHeightAt(g, xy.x, xy.y));
  } else {
    s.position = positionAt(pos, p + ".position");
  }
  ifPresent(e, "jitter", [&](const json& v) { s.jitterRadius = lengthAt(v, p + ".jitter", true); });
  ifPresent(e, "velocity", [&](const json& v) { s.initialVelocity = vec3(v, p + ".velocity"); });
  if (e.contains("above_ground"))
    return std::make_unique<AboveGroundSource>(
        Vec2{s.position.x, s.position.y}, coordinateAt(e["above_ground"], p + ".above_ground"), s.jitterRadius, s.initialVelocity,
        e.contains("spread") ? number(e["spread"], p + ".spread") : 0.0);
  return within(p, [&] { return std::unique_ptr<Emitter>(std::make_unique<SourceEmitter>(s)); });
}

// Waves: particles in a band of the sea along the coast, pushed towards it.
std::unique_ptr<Emitter> coastEmitter(const json& e, const std::string& p, const Box3& box, double waterLevel) {
  allowKeys(e, p, {"kind", "area", "band", "depth", "speed", "velocity"});
  CoastEmitterParams c;
  c.waterLevel = waterLevel;
  if (e.contains("area")) c.area = areaOf(e, p, box);
  ifPresent(e, "band", [&](const json& v) { c.band = lengthAt(v, p + ".band", true); });
  ifPresent(e, "depth", [&](const json& v) { c.depth = coordinateAt(v, p + ".depth"); });
  ifPresent(e, "speed", [&](const json& v) { c.speed = number(v, p + ".speed"); });
  ifPresent(e, "velocity", [&](const json& v) { c.velocity = vec3(v, p + ".velocity"); });
  return within(p, [&] { return std::unique_ptr<Emitter>(std::make_unique<CoastEmitter>(c)); });
}

// Particles released just above every part of the ground in an area, along its normal.
std::unique_ptr<Emitter> surfaceEmitter(const json& e, const std::string& p, const Box3& box) {
  allowKeys(e, p, {"kind", "area", "offset", "normal_speed", "velocity"});
  SurfaceEmitterParams s;
  if (e.contains("area")) s.area = areaOf(e, p, box);
  ifPresent(e, "offset", [&](const json& v) { s.offset = coordinateAt(v, p + ".offset"); });
  ifPresent(e, "normal_speed", [&](const json& v) { s.normalSpeed = number(v, p + ".normal_speed"); });
  ifPresent(e, "velocity", [&](const json& v) { s.initialVelocity = vec3(v, p + ".velocity"); });
  return within(p, [&] { return std::unique_ptr<Emitter>(std::make_unique<SurfaceEmitter>(s)); });
}

// Particles released along a drawn stroke.
std::unique_ptr<Emitter> strokeEmitter(const json& e, const std::string& p) {
  allowKeys(e, p, {"kind", "points", "jitter", "tangent_speed", "velocity"});
  StrokeEmitterParams s;
  s.points = strokePoints(e, p);
  ifPresent(e, "jitter", [&](const json& v) { s.jitterRadius = lengthAt(v, p + ".jitter", true); });
  ifPresent(e, "tangent_speed", [&](const json& v) { s.tangentSpeed = number(v, p + ".tangent_speed"); });
  ifPresent(e, "velocity", [&](const json& v) { s.initialVelocity = vec3(v, p + ".velocity"); });
  return within(p, [&] { return std::unique_ptr<Emitter>(std::make_unique<StrokeEmitter>(std::move(s))); });
}

std::unique_ptr<Emitter> buildEmitter(const json& e, const terrain::ErodibleTerrain& g, double waterLevel) {
  const std::string p = "erosion.emitter";
  if (!e.is_object() || !e.contains("kind")) throw InputError(p + ".kind", "is missing (rain, source, coast, surface or stroke)");
  const std::string kind = text(e["kind"], p + ".kind");
  const Box3 box = g.bounds();
  if (kind == "rain") return rainEmitter(e, p, g, box, waterLevel);
  if (kind == "source") return sourceEmitter(e, p, g);
  if (kind == "coast") return coastEmitter(e, p, box, waterLevel);
  if (kind == "surface") return surfaceEmitter(e, p, box);
  if (kind == "stroke") return strokeEmitter(e, p);
  throw InputError(p + ".kind", "'" + kind + "' is not an emitter (rain, source, coast, surface, stroke)");
}

}  // namespace Atoll::io::erosion_section
