#pragma once
/// @file EnvironmentSampling.h
/// @brief The environment's variables (Variables.h) as arrays, sampled at every grid sample or at
/// any points, ready to bind to the compiled expressions. Private to the ecosystem engine.
#include <vector>

#include "atoll/ecosystem/Ecosystem.h"
#include "atoll/ecosystem/Expression.h"
#include "atoll/ecosystem/SkeletonFields.h"

namespace Atoll::ecosystem::detail {

/// @brief Every variable of the catalogue at `count` points (the constants water_level, time and
/// age are bound as constants).
struct SampledVariables {
  std::size_t count = 0;
  std::vector<Vec3> position, normal, gradient, current;
  std::vector<double> x, y, height, depth, slope, speed;
  std::vector<double> temperature;  ///< T = T0 − c · max(0, depth) [°C]
  double surfaceTemperature = 0.0;  ///< T0 [°C]
  double temperatureLapse = 0.0;    ///< c [°C/m]
  std::vector<std::vector<double>> materials;
  std::vector<std::vector<Vec3>> materialGradients;
  std::vector<std::vector<double>> typeDistance, typeInside;
  std::vector<std::vector<Vec3>> typeDirection;

  /// @brief Bindings of these arrays for an expression compiled against the catalogue.
  Bindings bind(double waterLevel, double time, double age) const;
};

/// @brief The variables at every sample of the environment's grid (row-major, the grid's order),
/// with the objects' skeleton fields per type; the water `temperatureLapse` c colder per metre of
/// depth [°C/m] than env.temperature.
SampledVariables sampleGrid(const Environment& env, const std::vector<SkeletonField>& typeFields, double temperatureLapse);

/// @brief Replaces type `type`'s distance, inside and direction arrays of grid samples `s` by
/// those of `field` (the type's objects changed).
void sampleTypeField(SampledVariables& s, std::size_t type, const SkeletonField& field);

/// @brief The variables at `points` [m], interpolated bilinearly from `grid` (sampled on `geometry`);
/// the temperature from the interpolated depth; zeros for a type whose grid arrays are empty.
SampledVariables sampleAt(const SampledVariables& grid, const GridGeometry& geometry, const std::vector<Vec2>& points);

/// @brief The skeleton fields of every type t for `objects`, computed where read[t] is set (an
/// expression reads them) and left empty elsewhere.
std::vector<SkeletonField> typeFields(const GridGeometry& geometry, const std::vector<char>& read,
                                      const std::vector<EnvironmentalObject>& objects);

/// @brief A grid of expression values safe to fit on: NaN and -inf become the lowest finite value
/// less one, +inf the highest plus one (all 0 when none is finite).
Grid<double> finiteField(Grid<double> field);

}  // namespace Atoll::ecosystem::detail
