#pragma once
/// @file PiecewiseLinear.h
/// @brief A 1D function through knots, linear between them and constant beyond the ends.
#include <vector>

namespace Atoll {

/// @brief y(x) through knots (x_k, y_k) with strictly increasing x_k; constant outside [x_0, x_n].
class PiecewiseLinear {
 public:
  PiecewiseLinear() = default;
  /// @brief Knots must be non-empty with strictly increasing x (checked by the caller's validation).
  PiecewiseLinear(std::vector<double> xs, std::vector<double> ys);

  /// @brief Value at x.
  double operator()(double x) const;
  const std::vector<double>& xs() const { return xs_; }
  const std::vector<double>& ys() const { return ys_; }
  bool empty() const { return xs_.empty(); }

 private:
  std::vector<double> xs_;
  std::vector<double> ys_;
};

}  // namespace Atoll
