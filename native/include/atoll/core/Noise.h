#pragma once
/// @file Noise.h
/// @brief Deterministic gradient-free value noise and its fractal sum, for synthetic initial
/// terrains. A pure function of (seed, position): the same everywhere, whatever the threads.
#include <cmath>
#include <cstdint>
#include <limits>

#include "atoll/core/Random.h"

namespace Atoll {

/// @brief Value noise in [-1, 1] on an integer lattice, smoothly (quintic) interpolated.
inline double valueNoise(double x, double y, std::uint64_t seed) {
  // NaN, infinite or beyond any lattice index (2^62): no noise there, NaN as IEEE would say.
  if (!(std::abs(x) < 0x1.0p62 && std::abs(y) < 0x1.0p62)) return std::numeric_limits<double>::quiet_NaN();
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  auto lattice = [&](std::int64_t i, std::int64_t j) {
    const std::uint64_t h =
        mix64(seed ^ mix64(static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ULL ^ mix64(static_cast<std::uint64_t>(j))));
    return static_cast<double>(h >> 11) * 0x1.0p-52 - 1.0;
  };
  auto fade = [](double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); };
  const double u = fade(x - fx), v = fade(y - fy);
  const double a = lattice(ix, iy), b = lattice(ix + 1, iy), c = lattice(ix, iy + 1), d = lattice(ix + 1, iy + 1);
  return (a + (b - a) * u) + ((c + (d - c) * u) - (a + (b - a) * u)) * v;
}

/// @brief Fractal sum of `octaves` value noises, each twice the frequency and `gain` the amplitude.
inline double fractalNoise(double x, double y, std::uint64_t seed, int octaves, double gain = 0.5) {
  double sum = 0.0, amplitude = 1.0, norm = 0.0;
  for (int o = 0; o < octaves; ++o) {
    sum += amplitude * valueNoise(x, y, seed + static_cast<std::uint64_t>(o) * 1013);
    norm += amplitude;
    amplitude *= gain;
    x *= 2.0;
    y *= 2.0;
  }
  return sum / norm;
}

}  // namespace Atoll
