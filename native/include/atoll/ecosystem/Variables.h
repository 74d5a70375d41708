#pragma once
/// @file Variables.h
/// @brief The variables a fitness ω or skeleton fitting Γ expression sees (thesis §3.4.1): the
/// environment E = (H, W, L, M) at the point evaluated, and where the objects of every type lie.
///
/// The catalogue has a fixed order, so a variable's index (its binding's index) is known from
/// the counts of materials and types alone:
///   0 p            vector  position [m], z = the terrain's height there
///   1 x            scalar  p.x [m]
///   2 y            scalar  p.y [m]
///   3 height       scalar  height of the terrain h [m] (absolute, not relative to the water)
///   4 depth        scalar  water level − height [m]: > 0 under water, < 0 on land
///   5 slope        scalar  |∇h| [1] (rise over run)
///   6 normal       vector  unit upward normal of the terrain
///   7 gradient     vector  ∇h, z = 0 [1]
///   8 water_level  scalar  the water level L [m]
///   9 current      vector  the water current W [m/s]
///  10 speed        scalar  |W| [m/s]
///  11 time         scalar  time of the simulation [s]
///  12 age          scalar  age of the object evaluated [s] (0 for one not yet placed)
///  13 temperature  scalar  the water's temperature [°C]: the surface temperature T0 (with the
///                          temperature events, Events.h) less temperatureLapse per metre of
///                          depth; T0 on land
/// then for each material M, in the order given: M (scalar, its amount) and grad_M (vector ∇M,
/// z = 0, [amount/m]); then for each object type T, in the order given: distance_T (scalar, to
/// the nearest skeleton of an object of type T [m]), direction_T (vector, unit, towards it) and
/// inside_T (scalar, 1 inside a region of type T, else 0).
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "atoll/ecosystem/Expression.h"

namespace Atoll::ecosystem {

/// @brief Indices of the built-in variables in the catalogue.
enum class Builtin : std::size_t {
  Position,
  X,
  Y,
  Height,
  Depth,
  Slope,
  Normal,
  Gradient,
  WaterLevel,
  Current,
  Speed,
  Time,
  Age,
  Temperature,
};

/// @brief How many built-in variables come before the materials' ones.
inline constexpr std::size_t kBuiltinVariableCount = 14;

/// @brief A built-in variable: its name, kind, unit and meaning (for documentation and the UI).
struct BuiltinVariable {
  std::string_view name;
  ValueKind kind;
  std::string_view unit;
  std::string_view meaning;
};

/// @brief The built-in variables, in catalogue order (index = Builtin).
const std::vector<BuiltinVariable>& builtinVariables();

/// @brief Index of built-in variable `b`.
constexpr std::size_t variableIndex(Builtin b) { return static_cast<std::size_t>(b); }
/// @brief Index of the amount of material `m` (its position among the materials).
constexpr std::size_t materialVariable(std::size_t m) { return kBuiltinVariableCount + 2 * m; }
/// @brief Index of the gradient grad_M of material `m`.
constexpr std::size_t materialGradientVariable(std::size_t m) { return kBuiltinVariableCount + 2 * m + 1; }
/// @brief Index of distance_T of type `t`, with `materialCount` materials before it.
constexpr std::size_t typeDistanceVariable(std::size_t materialCount, std::size_t t) {
  return kBuiltinVariableCount + 2 * materialCount + 3 * t;
}
/// @brief Index of direction_T of type `t`.
constexpr std::size_t typeDirectionVariable(std::size_t materialCount, std::size_t t) {
  return typeDistanceVariable(materialCount, t) + 1;
}
/// @brief Index of inside_T of type `t`.
constexpr std::size_t typeInsideVariable(std::size_t materialCount, std::size_t t) {
  return typeDistanceVariable(materialCount, t) + 2;
}

/// @brief Whether `name` is a valid material or type name: [a-z_][a-z0-9_]*, at most 64 characters.
bool isValidName(std::string_view name);

/// @brief The names no material or type may take: the built-in variables, the functions and the
/// words of the expression language (and, or, not).
const std::vector<std::string>& reservedNames();

/// @brief The variables an expression of the ecosystem sees, in the order above.
/// @throws InputError naming "materials.<name>" or "types.<name>" for a name that is not an
/// identifier, is reserved, or whose variables clash with another's (a material "distance_reef"
/// and a type "reef"; a name given twice).
std::vector<VariableInfo> environmentVariables(const std::vector<std::string>& materials, const std::vector<std::string>& types);

}  // namespace Atoll::ecosystem
