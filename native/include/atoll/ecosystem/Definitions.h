#pragma once
/// @file Definitions.h
/// @brief The ecosystem's definitions (thesis §3.3): the environmental materials M and the types
/// of environmental objects an expert declares, as plain data, and their compiled form. A
/// definitions file (docs/ecosystem-definitions.md) is read into these by io/EcosystemDefinitions.h.
#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "atoll/ecosystem/Expression.h"
#include "atoll/ecosystem/HeightModifiers.h"
#include "atoll/ecosystem/MaterialTransport.h"
#include "atoll/ecosystem/Skeleton.h"

namespace Atoll::ecosystem {

/// @brief An environmental material (§3.5.1): an abstract amount per point (sand, nutrients,
/// coral limestone...), not a layer on the ground. It spreads and decays following eq. 3.7,
/// moved by the warp Φ = m ∇H + ν W.
struct MaterialDefinition {
  std::string name;         ///< identifier used in expressions ([a-z_][a-z0-9_]*)
  std::string description;  ///< one line, for people
  double diffusion = 0.0;   ///< diffusion rate D [m²/s], >= 0
  double decay = 0.01;      ///< decay rate k [1/s], in ]0, 1]: what lets the field reach a steady state
  double transport = 0.0;   ///< water-transport factor ν [1], >= 0: how much the current W carries it
  double mass = 0.0;        ///< mass m [m/s per unit slope]: how fast it slides down the slope (< 0: up)
  double hardness = 1.0;    ///< erosion hardness factor [1], > 0: multiplies the ground's resistance to
                            ///< erosion where it lies; 1 changes nothing, > 1 resists more, < 1 erodes more easily
  bool operator==(const MaterialDefinition&) const = default;
};

/// @brief How an object deflects the water currents (§3.5.3): a regularised Kelvinlet.
enum class CurrentEffect {
  None,   ///< leaves the currents alone
  Scale,  ///< s_ε: obstruction (strength < 0 slows the current around it) or push (> 0)
  Grab,   ///< g_ε: diversion, the current pulled along the skeleton (a curve's tangent)
};

/// @brief An object's effect on the currents.
struct CurrentModifier {
  CurrentEffect effect = CurrentEffect::None;
  double radius = 0.0;    ///< radial scale ε [m], > 0 unless the effect is None
  double strength = 0.0;  ///< speed change at the skeleton [m/s]
  bool operator==(const CurrentModifier&) const = default;
};

/// @brief A rate of a material an object exchanges with the environment.
struct MaterialRate {
  std::string material;  ///< a MaterialDefinition's name
  double rate = 0.0;     ///< [amount/s], >= 0
  bool operator==(const MaterialRate&) const = default;
};

/// @brief A type of environmental object (§3.3.2): its skeleton, where it fits (ω, Γ), when it
/// dies, its size, and its modifiers E+ on the environment.
struct ObjectTypeDefinition {
  std::string name;         ///< identifier used in expressions (distance_<name>...)
  std::string description;  ///< one line, for people
  SkeletonKind skeleton = SkeletonKind::Point;
  std::string fitness;                   ///< ω, an expression (Expression.h): a score, 1 = ideal, <= 0 = cannot live here
  std::string fitting;                   ///< Γ, an expression, higher is better; empty: the fitness
  double survivalThreshold = 0.1;        ///< T_ω in [0, 1[: an object whose fitness falls below it dies
  double targetSize = 1.0;               ///< > 0: radius [m] of a point, length [m] of a curve, area [m²] of a region
  CoarseHeight heightFunction;           ///< the coarse height function H_o+ (HeightModifiers.h)
  std::vector<MaterialRate> deposition;  ///< D_M, what it releases around its skeleton
  std::vector<MaterialRate> absorption;  ///< A_M, what it takes from around its skeleton
  double exchangeRadius = 5.0;  ///< σ [m] of the Gaussian kernel of distance to the skeleton over which it exchanges, > 0
  double growthTime = 0.0;      ///< time to full size [s], >= 0: γ(age) = min(1, age / growthTime), 1 when 0
  CurrentModifier currents;
  std::array<double, 3> color{0.5, 0.5, 0.5};  ///< display colour, linear RGB in [0, 1]
  bool operator==(const ObjectTypeDefinition& other) const;
};

/// @brief Everything an ecosystem is made of: its materials and object types, each list in
/// the order of the expressions' variables (Variables.h).
struct Definitions {
  std::string description;  ///< one line, for people
  std::vector<MaterialDefinition> materials;
  std::vector<ObjectTypeDefinition> types;
  bool operator==(const Definitions&) const = default;
};

/// @brief The most materials and object types one set of definitions may have.
inline constexpr std::size_t kMaxMaterials = 256;
inline constexpr std::size_t kMaxObjectTypes = 256;
/// @brief The largest target area of a region [m²] (a square of the world's largest length).
inline constexpr double kMaxTargetArea = 4e14;

/// @brief The compiled expressions of one object type.
struct CompiledObjectType {
  Expression fitness;  ///< ω
  Expression fitting;  ///< Γ (a copy of the fitness when the type gives none)
};

/// @brief Definitions checked, with every expression compiled against their variables.
struct CompiledDefinitions {
  Definitions definitions;
  std::vector<VariableInfo> variables;    ///< environmentVariables() of the materials and types
  std::vector<CompiledObjectType> types;  ///< in the order of definitions.types
  /// @brief Index of the material or type called `name`, or -1.
  int materialIndex(const std::string& name) const;
  int typeIndex(const std::string& name) const;
};

/// @brief Checks every value of the definitions except the expressions' text.
/// @throws InputError naming the field: "materials.sand.decay", "types.reef.deposition.sand",
/// "types.reef.target_length"..., for a bad name, a negative rate, an unknown material, a size
/// <= 0, a threshold out of [0, 1[, a colour out of [0, 1]...
void validateDefinitions(const Definitions& definitions);

/// @brief The seed the expressions of type `typeName` get from the definitions' seed: each type
/// its own noise and random, the same whatever the order of the types.
std::uint64_t typeSeed(std::uint64_t seed, const std::string& typeName);

/// @brief Validates the definitions and compiles each type's fitness ("types.<name>.fitness")
/// and fitting ("types.<name>.fitting") against environmentVariables(), with typeSeed().
/// @throws InputError naming the field (ExpressionError, with the column, for an expression).
CompiledDefinitions compileDefinitions(const Definitions& definitions, std::uint64_t seed = 0);

/// @brief How the material moves (MaterialTransport.h).
MaterialProperties transportProperties(const MaterialDefinition& material);

/// @brief The JSON names of the enums, as a definitions file writes them.
const char* skeletonName(SkeletonKind kind);
const char* heightShapeName(CoarseShape shape);           ///< Plateau is "flat"
const char* heightCategoryName(HeightCategory category);  ///< "G", "A" or "F"
const char* currentEffectName(CurrentEffect effect);

}  // namespace Atoll::ecosystem
