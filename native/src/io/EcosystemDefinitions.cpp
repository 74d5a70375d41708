#include "atoll/io/EcosystemDefinitions.h"

#include <fstream>
#include <sstream>

#include "atoll/core/Error.h"

namespace Atoll::io {
namespace {

using namespace ecosystem;
using namespace json_fields;

// "one of a, b, c" for the message of a bad enum value.
template <std::size_t N>
std::string oneOf(const char* const (&names)[N]) {
  std::string list;
  for (const char* n : names) list += std::string(list.empty() ? "" : ", ") + n;
  return "one of " + list;
}

template <class E, std::size_t N>
E enumAt(const json& v, const std::string& path, const char* const (&names)[N], const E (&values)[N]) {
  if (!v.is_string()) throw InputError(path, "must be " + oneOf(names) + ", got " + shown(v));
  const std::string s = v.get<std::string>();
  for (std::size_t k = 0; k < N; ++k)
    if (s == names[k]) return values[k];
  throw InputError(path, "\"" + s + "\" is not " + oneOf(names));
}

const json& required(const json& obj, const char* key, const std::string& path, const std::string& why) {
  auto it = obj.find(key);
  if (it == obj.end() || it->is_null()) throw InputError(path.empty() ? key : path + "." + key, "is missing: " + why);
  return *it;
}

MaterialDefinition readMaterial(const std::string& name, const json& j) {
  const std::string p = "materials." + name;
  object(j, p);
  allowKeys(j, p, {"description", "diffusion", "decay", "transport", "mass", "hardness"});
  MaterialDefinition m;
  m.name = name;
  ifPresent(j, "description", [&](const json& v) { m.description = text(v, p + ".description"); });
  ifPresent(j, "diffusion", [&](const json& v) { m.diffusion = number(v, p + ".diffusion"); });
  ifPresent(j, "decay", [&](const json& v) { m.decay = number(v, p + ".decay"); });
  ifPresent(j, "transport", [&](const json& v) { m.transport = number(v, p + ".transport"); });
  ifPresent(j, "mass", [&](const json& v) { m.mass = number(v, p + ".mass"); });
  ifPresent(j, "hardness", [&](const json& v) { m.hardness = number(v, p + ".hardness"); });
  return m;
}

std::vector<MaterialRate> readRates(const json& j, const std::string& p) {
  object(j, p);
  std::vector<MaterialRate> rates;
  for (const auto& [material, v] : j.items()) rates.push_back({material, number(v, p + "." + material)});
  return rates;
}

constexpr const char* kShapeNames[] = {"none", "cone", "dome", "sphere", "cylinder", "flat", "plateau"};
constexpr CoarseShape kShapes[] = {CoarseShape::None,     CoarseShape::Cone,    CoarseShape::Dome,   CoarseShape::Dome,
                                   CoarseShape::Cylinder, CoarseShape::Plateau, CoarseShape::Plateau};
constexpr const char* kCategoryNames[] = {"G", "A", "F"};
constexpr HeightCategory kCategories[] = {HeightCategory::Ground, HeightCategory::Altitude, HeightCategory::Surface};
constexpr const char* kSkeletonNames[] = {"point", "curve", "region"};
constexpr SkeletonKind kSkeletons[] = {SkeletonKind::Point, SkeletonKind::Curve, SkeletonKind::Region};
constexpr const char* kEffectNames[] = {"none", "scale", "grab"};
constexpr CurrentEffect kEffects[] = {CurrentEffect::None, CurrentEffect::Scale, CurrentEffect::Grab};
constexpr const char* kTargetKeys[] = {"target_radius", "target_length", "target_area"};

CoarseHeight readHeightFunction(const json& j, const std::string& p) {
  allowKeys(j, p, {"shape", "category", "height", "depth", "radius"});
  CoarseHeight h;
  h.shape = enumAt(required(j, "shape", p, "the shape of the coarse height function (" + oneOf(kShapeNames) + ")"), p + ".shape",
                   kShapeNames, kShapes);
  if (h.shape == CoarseShape::None) {
    allowKeys(j, p, {"shape"});  // "none" takes nothing else
    return h;
  }
  h.category = enumAt(required(j, "category", p, "G (from the terrain's zero), A (from the water level) or F (on the surface)"),
                      p + ".category", kCategoryNames, kCategories);
  // The amplitude: a depth below the water level for A, a height for G and F.
  const bool byDepth = h.category == HeightCategory::Altitude;
  const char* given = byDepth ? "depth" : "height";
  const char* other = byDepth ? "height" : "depth";
  if (j.contains(other))
    throw InputError(p + "." + other, std::string("category \"") + heightCategoryName(h.category) + "\" takes a " + given +
                                          (byDepth ? ": the depth of the object's top below the water level"
                                                   : "; a depth is only for category \"A\" (from the water level)"));
  ifPresent(j, given, [&](const json& v) { h.amplitude = number(v, p + "." + given); });
  h.radius = number(required(j, "radius", p, "how far the shape reaches from the skeleton [m]"), p + ".radius");
  return h;
}

CurrentModifier readCurrents(const json& j, const std::string& p) {
  allowKeys(j, p, {"effect", "radius", "strength"});
  CurrentModifier c;
  c.effect = enumAt(required(j, "effect", p, oneOf(kEffectNames)), p + ".effect", kEffectNames, kEffects);
  if (c.effect == CurrentEffect::None) {
    allowKeys(j, p, {"effect"});
    return c;
  }
  c.radius = number(required(j, "radius", p, "the radius ε of the Kelvinlet [m]"), p + ".radius");
  c.strength = number(required(j, "strength", p, "the speed change at the skeleton [m/s]"), p + ".strength");
  return c;
}

ObjectTypeDefinition readType(const std::string& name, const json& j) {
  const std::string p = "types." + name;
  object(j, p);
  allowKeys(
      j, p,
      {"description", "skeleton", "fitness", "fitting", "survival_threshold", "target_radius", "target_length", "target_area",
       "height_function", "deposition", "absorption", "exchange_radius", "growth_time", "currents", "color"});
  ObjectTypeDefinition t;
  t.name = name;
  ifPresent(j, "description", [&](const json& v) { t.description = text(v, p + ".description"); });
  t.skeleton = enumAt(required(j, "skeleton", p, oneOf(kSkeletonNames)), p + ".skeleton", kSkeletonNames, kSkeletons);
  t.fitness = text(required(j, "fitness", p, "the fitness expression ω of the type"), p + ".fitness");
  ifPresent(j, "fitting", [&](const json& v) { t.fitting = text(v, p + ".fitting"); });
  ifPresent(j, "survival_threshold", [&](const json& v) { t.survivalThreshold = number(v, p + ".survival_threshold"); });

  const std::size_t kind = static_cast<std::size_t>(t.skeleton);
  for (std::size_t k = 0; k < 3; ++k) {
    if (k == kind || !j.contains(kTargetKeys[k])) continue;
    throw InputError(p + "." + kTargetKeys[k], std::string("is for ") + kSkeletonNames[k] + " skeletons; a " +
                                                   kSkeletonNames[kind] + "'s size is its " + kTargetKeys[kind]);
  }
  static const char* const kTargetWhat[] = {"the radius of the object [m]", "the length of the curve [m]",
                                            "the area of the region [m²]"};
  t.targetSize = number(required(j, kTargetKeys[kind], p, kTargetWhat[kind]), p + "." + kTargetKeys[kind]);

  ifPresent(j, "height_function", [&](const json& v) { t.heightFunction = readHeightFunction(v, p + ".height_function"); });
  ifPresent(j, "deposition", [&](const json& v) { t.deposition = readRates(v, p + ".deposition"); });
  ifPresent(j, "absorption", [&](const json& v) { t.absorption = readRates(v, p + ".absorption"); });
  ifPresent(j, "exchange_radius", [&](const json& v) { t.exchangeRadius = number(v, p + ".exchange_radius"); });
  ifPresent(j, "growth_time", [&](const json& v) { t.growthTime = number(v, p + ".growth_time"); });
  ifPresent(j, "currents", [&](const json& v) { t.currents = readCurrents(v, p + ".currents"); });
  ifPresent(j, "color", [&](const json& v) {
    if (!v.is_array() || v.size() != 3)
      throw InputError(p + ".color",
                       "must be [r, g, b] in [0, 1], got " + (v.is_array() ? std::to_string(v.size()) + " values" : shown(v)));
    for (std::size_t k = 0; k < 3; ++k) t.color[k] = number(v[k], p + ".color[" + std::to_string(k) + "]");
  });
  return t;
}

json ratesJson(const std::vector<MaterialRate>& rates) {
  json o = json::object();
  for (const MaterialRate& r : rates) o[r.material] = r.rate;
  return o;
}

}  // namespace

Definitions readDefinitionsJson(const json& document) {
  if (!document.is_object()) throw InputError("definitions", "must be a JSON object, got " + shown(document));
  allowKeys(document, "", {"schema", "version", "description", "materials", "types"});
  const json& schema =
      required(document, "schema", "", std::string("a definitions file starts with \"schema\": \"") + kDefinitionsSchema + "\"");
  if (!schema.is_string() || schema.get<std::string>() != kDefinitionsSchema)
    throw InputError("schema", std::string("must be \"") + kDefinitionsSchema + "\", got " + shown(schema));
  const json& version = required(document, "version", "", "the version of the format, " + std::to_string(kDefinitionsVersion));
  const int v = integer(version, "version");
  if (v != kDefinitionsVersion)
    throw InputError("version", "ecosystem definitions version " + std::to_string(v) + " is not supported (this Atoll reads " +
                                    std::to_string(kDefinitionsVersion) + ")");

  Definitions d;
  ifPresent(document, "description", [&](const json& x) { d.description = text(x, "description"); });
  ifPresent(document, "materials", [&](const json& x) {
    object(x, "materials");
    for (const auto& [name, m] : x.items()) d.materials.push_back(readMaterial(name, m));
  });
  ifPresent(document, "types", [&](const json& x) {
    object(x, "types");
    for (const auto& [name, t] : x.items()) d.types.push_back(readType(name, t));
  });
  validateDefinitions(d);
  return d;
}

Definitions readDefinitions(const std::string& jsonText) {
  json document;
  try {
    document = parseJsonText(jsonText);
  } catch (const InputError& e) {
    if (e.field() != "scene") throw;  // a key given twice, with its path
    throw InputError("definitions", e.detail());
  }
  try {
    return readDefinitionsJson(document);
  } catch (const json::exception& e) {  // a value of a kind the reader did not expect
    throw InputError("definitions", "has a value of the wrong kind: " + plainMessage(e.what()));
  }
}

Definitions readDefinitionsFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot read ecosystem definitions file '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw IoError("cannot read ecosystem definitions file '" + path + "'");
  return readDefinitions(ss.str());
}

json definitionsJson(const Definitions& d) {
  json materials = json::object();
  for (const MaterialDefinition& m : d.materials)
    materials[m.name] = {{"description", m.description}, {"diffusion", m.diffusion}, {"decay", m.decay},
                         {"transport", m.transport},     {"mass", m.mass},           {"hardness", m.hardness}};
  json types = json::object();
  for (const ObjectTypeDefinition& t : d.types) {
    json o = {{"description", t.description},
              {"skeleton", skeletonName(t.skeleton)},
              {"fitness", t.fitness},
              {"survival_threshold", t.survivalThreshold},
              {kTargetKeys[static_cast<std::size_t>(t.skeleton)], t.targetSize},
              {"deposition", ratesJson(t.deposition)},
              {"absorption", ratesJson(t.absorption)},
              {"exchange_radius", t.exchangeRadius},
              {"growth_time", t.growthTime},
              {"color", {t.color[0], t.color[1], t.color[2]}}};
    if (!t.fitting.empty()) o["fitting"] = t.fitting;
    const CoarseHeight& h = t.heightFunction;
    o["height_function"] = {{"shape", heightShapeName(h.shape)}};
    if (h.shape != CoarseShape::None) {
      o["height_function"]["category"] = heightCategoryName(h.category);
      o["height_function"][h.category == HeightCategory::Altitude ? "depth" : "height"] = h.amplitude;
      o["height_function"]["radius"] = h.radius;
    }
    o["currents"] = {{"effect", currentEffectName(t.currents.effect)}};
    if (t.currents.effect != CurrentEffect::None) {
      o["currents"]["radius"] = t.currents.radius;
      o["currents"]["strength"] = t.currents.strength;
    }
    types[t.name] = std::move(o);
  }
  return {{"schema", kDefinitionsSchema},
          {"version", kDefinitionsVersion},
          {"description", d.description},
          {"materials", std::move(materials)},
          {"types", std::move(types)}};
}

std::string definitionsToJson(const Definitions& d, int indent) { return definitionsJson(d).dump(indent); }

}  // namespace Atoll::io
