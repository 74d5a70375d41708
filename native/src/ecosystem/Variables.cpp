#include "atoll/ecosystem/Variables.h"

#include <map>

#include "atoll/core/Error.h"

namespace Atoll::ecosystem {
namespace {

constexpr std::size_t kMaxNameLength = 64;

// The functions and words of the expression language (Expression.h): a material or type with one
// of these names would be ambiguous in an expression.
constexpr std::string_view kLanguageWords[] = {
    "min",   "max",    "clamp", "abs", "pow",    "sqrt",      "exp", "log", "floor", "gauss", "smoothstep", "step",
    "noise", "random", "vec",   "dot", "length", "normalize", "and", "or",  "not",   "true",  "false",
};

}  // namespace

const std::vector<BuiltinVariable>& builtinVariables() {
  using K = ValueKind;
  static const std::vector<BuiltinVariable> kBuiltins{
      {"p", K::Vector, "m", "position of the point evaluated; z is the terrain's height there"},
      {"x", K::Scalar, "m", "p.x"},
      {"y", K::Scalar, "m", "p.y"},
      {"height", K::Scalar, "m", "height of the terrain (absolute, not relative to the water level)"},
      {"depth", K::Scalar, "m", "water level - height: positive under water, negative on land"},
      {"slope", K::Scalar, "1", "|grad height|, rise over run (1 = 45 degrees)"},
      {"normal", K::Vector, "1", "unit upward normal of the terrain"},
      {"gradient", K::Vector, "1", "grad height, z = 0 (points uphill)"},
      {"water_level", K::Scalar, "m", "the water level"},
      {"current", K::Vector, "m/s", "the water current"},
      {"speed", K::Scalar, "m/s", "|current|"},
      {"time", K::Scalar, "s", "time of the simulation"},
      {"age", K::Scalar, "s", "age of the object evaluated (0 for one not yet placed)"},
      {"temperature", K::Scalar, "degC",
       "water temperature: the surface temperature less temperature_lapse per metre of depth (the surface "
       "temperature on land)"},
  };
  return kBuiltins;
}

bool isValidName(std::string_view name) {
  if (name.empty() || name.size() > kMaxNameLength) return false;
  if (!(name[0] == '_' || (name[0] >= 'a' && name[0] <= 'z'))) return false;
  for (char c : name)
    if (!(c == '_' || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'))) return false;
  return true;
}

const std::vector<std::string>& reservedNames() {
  static const std::vector<std::string> kReserved = [] {
    std::vector<std::string> names;
    for (const BuiltinVariable& b : builtinVariables()) names.emplace_back(b.name);
    for (std::string_view w : kLanguageWords) names.emplace_back(w);
    return names;
  }();
  return kReserved;
}

std::vector<VariableInfo> environmentVariables(const std::vector<std::string>& materials, const std::vector<std::string>& types) {
  std::vector<VariableInfo> vars;
  vars.reserve(kBuiltinVariableCount + 2 * materials.size() + 3 * types.size());
  // Who owns each variable name so far, for the message of a clash.
  std::map<std::string, std::string, std::less<>> owner;
  for (const BuiltinVariable& b : builtinVariables()) {
    vars.push_back({std::string(b.name), b.kind});
    owner.emplace(std::string(b.name), "the built-in variable '" + std::string(b.name) + "'");
  }
  for (std::string_view w : kLanguageWords) owner.emplace(std::string(w), "a word of the expression language");

  auto check = [&](const std::string& field, const std::string& name, const char* what) {
    if (!isValidName(name))
      throw InputError(field, "'" + name + "' is not a valid " + what +
                                  " name: use lower-case letters a-z, digits and _, starting with a letter or _, at most " +
                                  std::to_string(kMaxNameLength) + " characters");
  };
  auto add = [&](const std::string& field, const std::string& name, const std::string& variable, ValueKind kind,
                 const std::string& description) {
    auto [it, inserted] = owner.emplace(variable, description);
    if (!inserted) {
      if (variable == name)
        throw InputError(field, "the name '" + name + "' is already " + it->second + "; names must be unique");
      throw InputError(field, "its variable '" + variable + "' is already " + it->second + "; rename one of them");
    }
    vars.push_back({variable, kind});
  };

  for (const std::string& m : materials) {
    const std::string field = "materials." + m;
    check(field, m, "material");
    add(field, m, m, ValueKind::Scalar, "the material '" + m + "'");
    add(field, m, "grad_" + m, ValueKind::Vector, "the gradient of the material '" + m + "'");
  }
  for (const std::string& t : types) {
    const std::string field = "types." + t;
    check(field, t, "object type");
    // The type's own name is not a variable, but it is unique across materials and types too.
    auto [it, inserted] = owner.emplace(t, "the object type '" + t + "'");
    if (!inserted) throw InputError(field, "the name '" + t + "' is already " + it->second + "; names must be unique");
    add(field, t, "distance_" + t, ValueKind::Scalar, "the distance to the object type '" + t + "'");
    add(field, t, "direction_" + t, ValueKind::Vector, "the direction to the object type '" + t + "'");
    add(field, t, "inside_" + t, ValueKind::Scalar, "the inside of the object type '" + t + "'");
  }
  return vars;
}

}  // namespace Atoll::ecosystem
