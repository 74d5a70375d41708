#include "atoll/core/PiecewiseLinear.h"

#include <algorithm>

namespace Atoll {

PiecewiseLinear::PiecewiseLinear(std::vector<double> xs, std::vector<double> ys) : xs_(std::move(xs)), ys_(std::move(ys)) {}

double PiecewiseLinear::operator()(double x) const {
  if (xs_.empty()) return 0.0;
  if (x <= xs_.front()) return ys_.front();
  if (x >= xs_.back()) return ys_.back();
  const auto it = std::upper_bound(xs_.begin(), xs_.end(), x);
  const auto k = static_cast<std::size_t>(it - xs_.begin());
  const double x0 = xs_[k - 1], x1 = xs_[k];
  const double t = (x - x0) / (x1 - x0);
  return ys_[k - 1] + t * (ys_[k] - ys_[k - 1]);
}

}  // namespace Atoll
