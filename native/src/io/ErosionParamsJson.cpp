#include "atoll/io/ErosionParamsJson.h"

#include "atoll/core/Error.h"
#include "atoll/io/JsonFields.h"

namespace Atoll::io {

using namespace json_fields;
using nlohmann::json;

namespace {

void readMedium(const json& j, const std::string& path, erosion::Medium& m) {
  allowKeys(j, path, {"density", "viscosity", "drag"});
  ifPresent(j, "density", [&](const json& v) { m.density = number(v, path + ".density"); });
  ifPresent(j, "viscosity", [&](const json& v) { m.viscosity = number(v, path + ".viscosity"); });
  ifPresent(j, "drag", [&](const json& v) { m.drag = number(v, path + ".drag"); });
}

void readParticle(const json& j, const std::string& path, erosion::ParticleParams& p) {
  allowKeys(j, path,
            {"radius", "radius_max", "density", "grain_radius", "capacity", "initial_load", "restitution", "erosion",
             "deposition", "critical_shear", "shear_exponent", "flow_coupling"});
  const std::pair<const char*, double*> fields[] = {{"radius", &p.radius},
                                                    {"radius_max", &p.radiusMax},
                                                    {"density", &p.density},
                                                    {"grain_radius", &p.grainRadius},
                                                    {"capacity", &p.capacityFactor},
                                                    {"initial_load", &p.initialLoad},
                                                    {"restitution", &p.restitution},
                                                    {"erosion", &p.erosionFactor},
                                                    {"deposition", &p.depositionFactor},
                                                    {"critical_shear", &p.criticalShear},
                                                    {"shear_exponent", &p.shearExponent},
                                                    {"flow_coupling", &p.flowCoupling}};
  for (const auto& [key, target] : fields)
    ifPresent(j, key, [&, key = key, target = target](const json& v) { *target = number(v, path + "." + key); });
}

json mediumJson(const erosion::Medium& m) { return {{"density", m.density}, {"viscosity", m.viscosity}, {"drag", m.drag}}; }

}  // namespace

void readErosionParams(const json& s, const std::string& path, erosion::ErosionParams& P) {
  if (!s.is_object()) throw InputError(path, "must be an object");
  ifPresent(s, "particle", [&](const json& v) { readParticle(v, path + ".particle", P.particle); });
  ifPresent(s, "air", [&](const json& v) { readMedium(v, path + ".air", P.air); });
  ifPresent(s, "water", [&](const json& v) { readMedium(v, path + ".water", P.water); });
  ifPresent(s, "water_level", [&](const json& v) { P.waterLevel = number(v, path + ".water_level"); });
  ifPresent(s, "gravity", [&](const json& v) { P.gravity = number(v, path + ".gravity"); });
  ifPresent(s, "particles", [&](const json& v) { P.particlesPerIteration = integer(v, path + ".particles"); });
  ifPresent(s, "iterations", [&](const json& v) { P.iterations = integer(v, path + ".iterations"); });
  ifPresent(s, "time_step", [&](const json& v) { P.timeStep = number(v, path + ".time_step"); });
  ifPresent(s, "contact_time", [&](const json& v) { P.contactTime = number(v, path + ".contact_time"); });
  ifPresent(s, "lifetime", [&](const json& v) { P.lifetime = number(v, path + ".lifetime"); });
  ifPresent(s, "max_steps", [&](const json& v) { P.maxSteps = integer(v, path + ".max_steps"); });
  ifPresent(s, "max_bounces", [&](const json& v) { P.maxBounces = integer(v, path + ".max_bounces"); });
  ifPresent(s, "rest_speed", [&](const json& v) { P.restSpeed = number(v, path + ".rest_speed"); });
  ifPresent(s, "deposit_on_settle", [&](const json& v) { P.depositOnSettle = boolean(v, path + ".deposit_on_settle"); });
  ifPresent(s, "record_trajectories", [&](const json& v) { P.recordTrajectories = integer(v, path + ".record_trajectories"); });
  ifPresent(s, "seed", [&](const json& v) {
    if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<long long>() >= 0))
      throw InputError(path + ".seed", "must be a non-negative integer, got " + shown(v));
    P.seed = v.get<std::uint64_t>();
  });
}

json erosionParamsToJson(const erosion::ErosionParams& P) {
  const erosion::ParticleParams& p = P.particle;
  return {{"particle",
           {{"radius", p.radius},
            {"radius_max", p.radiusMax},
            {"density", p.density},
            {"grain_radius", p.grainRadius},
            {"capacity", p.capacityFactor},
            {"initial_load", p.initialLoad},
            {"restitution", p.restitution},
            {"erosion", p.erosionFactor},
            {"deposition", p.depositionFactor},
            {"critical_shear", p.criticalShear},
            {"shear_exponent", p.shearExponent},
            {"flow_coupling", p.flowCoupling}}},
          {"air", mediumJson(P.air)},
          {"water", mediumJson(P.water)},
          {"water_level", P.waterLevel},
          {"gravity", P.gravity},
          {"particles", P.particlesPerIteration},
          {"iterations", P.iterations},
          {"time_step", P.timeStep},
          {"contact_time", P.contactTime},
          {"lifetime", P.lifetime},
          {"max_steps", P.maxSteps},
          {"max_bounces", P.maxBounces},
          {"rest_speed", P.restSpeed},
          {"deposit_on_settle", P.depositOnSettle},
          {"record_trajectories", P.recordTrajectories},
          {"seed", P.seed}};
}

}  // namespace Atoll::io
