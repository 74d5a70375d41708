#include "atoll/core/CatmullRom.h"

#include <cmath>

#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"

namespace Atoll {

SampledCurve sampleCatmullRom(const std::vector<Vec2>& controls, double spacing, const std::string& field) {
  std::vector<Vec2> pts;
  for (const Vec2& p : controls)
    if (pts.empty() || length2(p - pts.back()) > 1e-18) pts.push_back(p);
  if (pts.size() < 2) throw InputError(field, "needs at least two distinct points");
  if (!(spacing > 0.0) || !std::isfinite(spacing))
    throw InputError(field, "sample spacing must be positive, got " + valueText(spacing));
  // The spline is at most a few times longer than its control polygon (centripetal, no loops).
  double polygon = 0.0;
  for (std::size_t k = 1; k < pts.size(); ++k) polygon += length(pts[k] - pts[k - 1]);
  if (!(polygon / spacing <= limits::kMaxCurveSamples))
    throw InputError(field, "is " + valueText(polygon) + " m long: sampled every " + valueText(spacing) + " m it needs " +
                                valueText(polygon / spacing) + " samples, at most " + valueText(limits::kMaxCurveSamples));
  return sampleCentripetalCatmullRom(pts, spacing);
}

}  // namespace Atoll
