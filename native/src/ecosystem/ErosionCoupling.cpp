#include "atoll/ecosystem/ErosionCoupling.h"

#include <cmath>
#include <string>

#include "atoll/core/Error.h"
#include "atoll/ecosystem/Ecosystem.h"

namespace Atoll::ecosystem {

Grid<float> groundHardness(const Environment& env, const Definitions& definitions, double halfCover) {
  if (!(std::isfinite(halfCover) && halfCover > 0.0))
    throw InputError("cover", "must be a positive amount per square metre, got " + valueText(halfCover));
  if (env.materials.size() != definitions.materials.size())
    throw InputError("materials", "the environment has " + std::to_string(env.materials.size()) + " material fields for " +
                                      std::to_string(definitions.materials.size()) + " materials");
  const GridGeometry& g = env.heights.geometry();
  Grid<double> logHardness(g, 0.0);
  for (std::size_t m = 0; m < definitions.materials.size(); ++m) {
    const double lnH = std::log(definitions.materials[m].hardness);
    if (lnH == 0.0) continue;
    const std::vector<double>& amount = env.materials[m].values();
    if (amount.size() != logHardness.size())
      throw InputError("materials", "field " + std::to_string(m) + " is not on the environment's grid");
    for (std::size_t k = 0; k < amount.size(); ++k) {
      const double a = std::isfinite(amount[k]) ? std::max(amount[k], 0.0) : 0.0;
      logHardness.values()[k] += lnH * a / (a + halfCover);
    }
  }
  Grid<float> hardness(g, 1.0f);
  for (std::size_t k = 0; k < hardness.size(); ++k) hardness.values()[k] = static_cast<float>(std::exp(logHardness.values()[k]));
  return hardness;
}

Grid<double> sedimentSupply(const Grid<float>& deposition, double rate) {
  if (!(std::isfinite(rate) && rate >= 0.0))
    throw InputError("rate", "must be a finite number >= 0 [amount/(m^3 s)], got " + valueText(rate));
  Grid<double> supply(deposition.geometry(), 0.0);
  for (std::size_t k = 0; k < supply.size(); ++k) {
    const double d = deposition.values()[k];
    supply.values()[k] = std::isfinite(d) && d > 0.0 ? rate * d : 0.0;
  }
  return supply;
}

}  // namespace Atoll::ecosystem
