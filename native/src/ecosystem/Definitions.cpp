#include "atoll/ecosystem/Definitions.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"
#include "atoll/ecosystem/Variables.h"

namespace Atoll::ecosystem {
namespace {

// Edit distance between two short names, for "did you mean".
std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string knownMaterials(const Definitions& d) {
  std::string list;
  for (const MaterialDefinition& m : d.materials) list += (list.empty() ? "" : ", ") + m.name;
  return list.empty() ? "none are defined" : list;
}

// " (did you mean 'sand'?)" when a material's name is close to `name`, else the known names.
std::string unknownMaterialHint(const Definitions& d, const std::string& name) {
  const MaterialDefinition* best = nullptr;
  std::size_t bestDistance = 0;
  for (const MaterialDefinition& m : d.materials) {
    const std::size_t e = editDistance(name, m.name);
    if (best == nullptr || e < bestDistance) best = &m, bestDistance = e;
  }
  if (best != nullptr && bestDistance <= std::max<std::size_t>(2, name.size() / 3))
    return "did you mean '" + best->name + "'? (materials: " + knownMaterials(d) + ")";
  return "materials: " + knownMaterials(d);
}

void requireFinite(double v, const std::string& field) {
  if (!std::isfinite(v)) throw InputError(field, "must be a finite number, got " + valueText(v));
}
void requireAtLeastZero(double v, const std::string& field, const char* what) {
  requireFinite(v, field);
  if (v < 0.0) throw InputError(field, std::string(what) + " must be >= 0, got " + valueText(v));
}
void requirePositive(double v, const std::string& field, const char* what) {
  requireFinite(v, field);
  if (!(v > 0.0)) throw InputError(field, std::string(what) + " must be > 0, got " + valueText(v));
}
void requireLength(double v, const std::string& field, const char* what) {
  requirePositive(v, field, what);
  if (v > limits::kMaxLength)
    throw InputError(field, std::string(what) + " must be at most " + valueText(limits::kMaxLength) + " m, got " + valueText(v));
}

void validateMaterial(const MaterialDefinition& m) {
  const std::string f = "materials." + m.name;
  requireAtLeastZero(m.diffusion, f + ".diffusion", "the diffusion rate D [m²/s]");
  requireFinite(m.decay, f + ".decay");
  if (!(m.decay > 0.0 && m.decay <= 1.0))
    throw InputError(
        f + ".decay",
        "the decay rate k [1/s] must be in ]0, 1] (k > 0 lets the material reach a steady state), got " + valueText(m.decay));
  requireAtLeastZero(m.transport, f + ".transport", "the water-transport factor ν");
  requireFinite(m.mass, f + ".mass");
  requirePositive(m.hardness, f + ".hardness", "the erosion hardness factor");
}

const char* targetKey(SkeletonKind k) {
  switch (k) {
    case SkeletonKind::Point:
      return "target_radius";
    case SkeletonKind::Curve:
      return "target_length";
    case SkeletonKind::Region:
      return "target_area";
  }
  return "target_radius";
}

void validateRates(const Definitions& d, const std::vector<MaterialRate>& rates, const std::string& field) {
  std::set<std::string> seen;
  for (const MaterialRate& r : rates) {
    const std::string f = field + "." + r.material;
    const bool known = std::any_of(d.materials.begin(), d.materials.end(), [&](const auto& m) { return m.name == r.material; });
    if (!known) throw InputError(f, "'" + r.material + "' is not a material: " + unknownMaterialHint(d, r.material));
    if (!seen.insert(r.material).second) throw InputError(f, "is given twice");
    requireAtLeastZero(r.rate, f, "a rate [amount/s]");
  }
}

void validateType(const Definitions& d, const ObjectTypeDefinition& t) {
  const std::string f = "types." + t.name;
  if (t.fitness.find_first_not_of(" \t\r\n") == std::string::npos)
    throw InputError(f + ".fitness", "is empty: every object type needs a fitness expression");
  requireFinite(t.survivalThreshold, f + ".survival_threshold");
  if (!(t.survivalThreshold >= 0.0 && t.survivalThreshold < 1.0))
    throw InputError(f + ".survival_threshold",
                     "must be in [0, 1[ (fitness scores 1 where the object fits best), got " + valueText(t.survivalThreshold));

  const std::string target = f + "." + targetKey(t.skeleton);
  if (t.skeleton == SkeletonKind::Region) {
    requirePositive(t.targetSize, target, "the target area [m²]");
    if (t.targetSize > kMaxTargetArea)
      throw InputError(target,
                       "the target area must be at most " + valueText(kMaxTargetArea) + " m², got " + valueText(t.targetSize));
  } else {
    requireLength(t.targetSize, target, t.skeleton == SkeletonKind::Curve ? "the target length [m]" : "the target radius [m]");
  }

  const CoarseHeight& h = t.heightFunction;
  const std::string hf = f + ".height_function";
  if (h.shape != CoarseShape::None) {
    const std::string amplitude = hf + (h.category == HeightCategory::Altitude ? ".depth" : ".height");
    requireFinite(h.amplitude, amplitude);
    if (std::abs(h.amplitude) > limits::kMaxLength)
      throw InputError(amplitude, "must be within ±" + valueText(limits::kMaxLength) + " m, got " + valueText(h.amplitude));
    requireLength(h.radius, hf + ".radius", "the radius of the shape [m]");
  }

  validateRates(d, t.deposition, f + ".deposition");
  validateRates(d, t.absorption, f + ".absorption");
  requireLength(t.exchangeRadius, f + ".exchange_radius", "the exchange radius [m]");
  requireAtLeastZero(t.growthTime, f + ".growth_time", "the growth time [s]");

  const CurrentModifier& c = t.currents;
  requireFinite(c.radius, f + ".currents.radius");
  requireFinite(c.strength, f + ".currents.strength");
  if (c.effect == CurrentEffect::None) {
    if (c.radius != 0.0 || c.strength != 0.0)
      throw InputError(f + ".currents.effect",
                       "is \"none\": an object that leaves the currents alone takes no radius or strength");
  } else {
    requireLength(c.radius, f + ".currents.radius", "the radius ε of the Kelvinlet [m]");
    if (std::abs(c.strength) > 1e5)
      throw InputError(f + ".currents.strength", "must be within ±1e+05 m/s, got " + valueText(c.strength));
  }

  for (std::size_t k = 0; k < 3; ++k) {
    const std::string cf = f + ".color[" + std::to_string(k) + "]";
    requireFinite(t.color[k], cf);
    if (t.color[k] < 0.0 || t.color[k] > 1.0) throw InputError(cf, "must be in [0, 1], got " + valueText(t.color[k]));
  }
}

std::vector<std::string> namesOf(const Definitions& d, bool materials) {
  std::vector<std::string> names;
  if (materials)
    for (const auto& m : d.materials) names.push_back(m.name);
  else
    for (const auto& t : d.types) names.push_back(t.name);
  return names;
}

}  // namespace

const char* skeletonName(SkeletonKind kind) {
  switch (kind) {
    case SkeletonKind::Point:
      return "point";
    case SkeletonKind::Curve:
      return "curve";
    case SkeletonKind::Region:
      return "region";
  }
  return "point";
}

const char* heightShapeName(CoarseShape shape) {
  switch (shape) {
    case CoarseShape::None:
      return "none";
    case CoarseShape::Cone:
      return "cone";
    case CoarseShape::Dome:
      return "dome";
    case CoarseShape::Cylinder:
      return "cylinder";
    case CoarseShape::Plateau:
      return "flat";
  }
  return "none";
}

const char* heightCategoryName(HeightCategory category) {
  switch (category) {
    case HeightCategory::Ground:
      return "G";
    case HeightCategory::Altitude:
      return "A";
    case HeightCategory::Surface:
      return "F";
  }
  return "F";
}

const char* currentEffectName(CurrentEffect effect) {
  switch (effect) {
    case CurrentEffect::None:
      return "none";
    case CurrentEffect::Scale:
      return "scale";
    case CurrentEffect::Grab:
      return "grab";
  }
  return "none";
}

void validateDefinitions(const Definitions& d) {
  if (d.materials.size() > kMaxMaterials)
    throw InputError("materials",
                     "has " + std::to_string(d.materials.size()) + " materials, at most " + std::to_string(kMaxMaterials));
  if (d.types.size() > kMaxObjectTypes)
    throw InputError("types",
                     "has " + std::to_string(d.types.size()) + " object types, at most " + std::to_string(kMaxObjectTypes));
  environmentVariables(namesOf(d, true), namesOf(d, false));  // names: valid, unique, no clashes
  for (const MaterialDefinition& m : d.materials) validateMaterial(m);
  for (const ObjectTypeDefinition& t : d.types) validateType(d, t);
}

std::uint64_t typeSeed(std::uint64_t seed, const std::string& typeName) {
  std::uint64_t h = 1469598103934665603ULL;  // FNV-1a of the name
  for (unsigned char c : typeName) h = (h ^ c) * 1099511628211ULL;
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (h | 1);  // splitmix64 finaliser of the pair
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

CompiledDefinitions compileDefinitions(const Definitions& definitions, std::uint64_t seed) {
  validateDefinitions(definitions);
  CompiledDefinitions out;
  out.definitions = definitions;
  out.variables = environmentVariables(namesOf(definitions, true), namesOf(definitions, false));
  out.types.reserve(definitions.types.size());
  for (const ObjectTypeDefinition& t : definitions.types) {
    const std::uint64_t s = typeSeed(seed, t.name);
    Expression fitness = Expression::compile(t.fitness, out.variables, "types." + t.name + ".fitness", s);
    Expression fitting =
        t.fitting.empty() ? fitness : Expression::compile(t.fitting, out.variables, "types." + t.name + ".fitting", s);
    out.types.push_back({std::move(fitness), std::move(fitting)});
  }
  return out;
}

MaterialProperties transportProperties(const MaterialDefinition& m) {
  MaterialProperties p;
  p.mass = m.mass;
  p.fluidFactor = m.transport;
  p.diffusion = m.diffusion;
  p.decay = m.decay;
  return p;
}

bool ObjectTypeDefinition::operator==(const ObjectTypeDefinition& o) const {
  const CoarseHeight &a = heightFunction, &b = o.heightFunction;
  // A height function without a shape is the same whatever its other values.
  const bool sameHeight =
      a.shape == b.shape &&
      (a.shape == CoarseShape::None || (a.category == b.category && a.amplitude == b.amplitude && a.radius == b.radius));
  return name == o.name && description == o.description && skeleton == o.skeleton && fitness == o.fitness &&
         fitting == o.fitting && survivalThreshold == o.survivalThreshold && targetSize == o.targetSize && sameHeight &&
         deposition == o.deposition && absorption == o.absorption && exchangeRadius == o.exchangeRadius &&
         growthTime == o.growthTime && currents == o.currents && color == o.color;
}

int CompiledDefinitions::materialIndex(const std::string& name) const {
  for (std::size_t k = 0; k < definitions.materials.size(); ++k)
    if (definitions.materials[k].name == name) return static_cast<int>(k);
  return -1;
}

int CompiledDefinitions::typeIndex(const std::string& name) const {
  for (std::size_t k = 0; k < definitions.types.size(); ++k)
    if (definitions.types[k].name == name) return static_cast<int>(k);
  return -1;
}

}  // namespace Atoll::ecosystem
