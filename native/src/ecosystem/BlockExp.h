#pragma once
/// @file BlockExp.h
/// @brief e^x without branches, so that the expression's loops over a block of points vectorise
/// (a call to std::exp stops the compiler from vectorising a loop; exp was a quarter of the time
/// of a fitness with a Gaussian bump). Private to the ecosystem layer.
///
/// Method: x = k ln 2 + r with k = round(x / ln 2) and |r| <= ln 2 / 2, r computed with ln 2 in
/// two parts (Cody and Waite) so that it is exact to rounding; e^r by its Taylor series to degree
/// 13 in Estrin's form (the first term left out is below 4e-18 relative); then 2^k applied as two
/// exact powers of two 2^(k/2), so that results below the smallest normal number come out as the
/// correctly scaled subnormal. Measured against std::exp over [-745, 710]: within 2 units in the
/// last place (tests/native/test_ecosystem_expression.cpp). x > 709.78 gives +inf, x < -745.2
/// gives 0, NaN gives NaN, as std::exp does.
#include <bit>
#include <cstdint>
#include <limits>

namespace Atoll::ecosystem::detail {

/// @brief 2^k for a double k holding an integer in [-1022, 1023], from its bits: k + 1.5·2^52
/// has k in the low bits of its mantissa.
inline double powerOfTwo(double k) {
  constexpr double kShift = 0x1.8p52;
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(k + kShift) - std::bit_cast<std::uint64_t>(kShift);
  return std::bit_cast<double>((bits + 1023u) << 52);
}

/// @brief e^x, within 2 ulp of the exact value, branch-free (see the file comment).
inline double blockExp(double x) {
  constexpr double kLog2e = 0x1.71547652b82fep0;
  constexpr double kLn2High = 0x1.62e42fee00000p-1;  // its low 21 bits are 0: k · kLn2High is exact
  constexpr double kLn2Low = 0x1.a39ef35793c76p-33;
  constexpr double kShift = 0x1.8p52;
  const double k = (x * kLog2e + kShift) - kShift;  // round to nearest
  const double r = (x - k * kLn2High) - k * kLn2Low;
  // Estrin's scheme: the same terms, summed pairwise, so that the chain of dependent operations
  // is 8 long instead of Horner's 26 (the loop is bound by that chain, not by the arithmetic).
  const double r2 = r * r, r4 = r2 * r2, r8 = r4 * r4;
  const double p01 = 1.0 + r, p23 = 0.5 + r * (1.0 / 6.0), p45 = 1.0 / 24.0 + r * (1.0 / 120.0),
               p67 = 1.0 / 720.0 + r * (1.0 / 5040.0), p89 = 1.0 / 40320.0 + r * (1.0 / 362880.0),
               p1011 = 1.0 / 3628800.0 + r * (1.0 / 39916800.0), p1213 = 1.0 / 479001600.0 + r * (1.0 / 6227020800.0);
  const double q0 = p01 + r2 * p23, q1 = p45 + r2 * p67, q2 = p89 + r2 * p1011;
  const double p = (q0 + r4 * q1) + r8 * (q2 + r4 * p1213);
  // For x in [-746, 710], k is in [-1076, 1024]: two halves in [-538, 512], each a normal power
  // of two. Beyond, e^x is 0 or +inf (selected after the arithmetic, which keeps the loop free of
  // branches); NaN fails both comparisons and stays NaN through p.
  const double low = (k * 0.5 + kShift) - kShift;  // round(k / 2)
  double e = p * powerOfTwo(low) * powerOfTwo(k - low);
  e = x < -746.0 ? 0.0 : e;
  e = x > 710.0 ? std::numeric_limits<double>::infinity() : e;
  return e;
}

}  // namespace Atoll::ecosystem::detail
