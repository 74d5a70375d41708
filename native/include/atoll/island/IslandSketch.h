#pragma once
/// @file IslandSketch.h
/// @brief Plain-data description of a coral reef island (thesis §2.4): the user's sketches
/// and the model parameters. Built from a scene file, from Python or from Blender strokes.
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "atoll/core/Vec2.h"
#include "atoll/island/Region.h"

namespace Atoll::island {

/// @brief A top-view ring: the hand-drawn outer boundary of one band of the island.
struct RingStroke {
  std::vector<Vec2> points;  ///< world XY [m], either orientation, any spacing
  bool closed = true;        ///< drawn as a closed (cyclic) stroke; an open one is accepted if its ends nearly meet
};

/// @brief A wind stroke (eq. 2.3): a Catmull-Rom curve whose direction displaces the terrain.
struct WindStroke {
  std::vector<Vec2> points;  ///< world XY [m], in the wind's direction
  double width = 60.0;       ///< sigma of the Gaussian falloff around the curve [m]
  double strength = 40.0;    ///< displacement on the curve itself [m]
};

/// @brief Coral growth parameters (§2.4.5). Depths are metres below the water level.
struct CoralParams {
  bool enabled = true;         ///< grow corals at all (false: subsided terrain only)
  double lagoonDepth = 6.0;    ///< coral/sand floor of the lagoon [m]
  double backReefDepth = 3.0;  ///< back reef, behind the crest [m]
  double crestDepth = 0.5;     ///< reef crest, just below the surface [m]
  double photicDepth = 30.0;   ///< corals grow no deeper than this [m]
  double crestStart = 0.6;     ///< where the crest begins inside the reef band, fraction in (0, 1)
  double smoothness = 0.5;     ///< k of the smooth max (eq. 2.7) [1/m]
};

/// @brief Where and how finely the island is sampled.
struct GridSpec {
  int nx = 512;                ///< samples along X
  int ny = 512;                ///< samples along Y
  std::optional<Vec2> size;    ///< extent [m]; default fits the abyss ring with a margin
  std::optional<Vec2> center;  ///< centre of the grid [m]; default the island centre
};

/// @brief Everything the island generator needs.
struct IslandSketch {
  std::optional<Vec2> center;                ///< island centre [m]; default centroid of the 'island' ring
  std::array<RingStroke, kRingCount> rings;  ///< indexed like kRingNames
  std::vector<Vec2> profile;                 ///< front view (s, z) [m]: s from the centre outwards, z height
  std::vector<WindStroke> wind;              ///< may be empty
  std::array<double, 6> resistance = {0.7, 0.2, 0.0,
                                      0.3, 0.6, 1.0};  ///< rho per band: island, beach, lagoon, reef, fore reef, abyss
  double waterLevel = 0.0;                             ///< L [m]
  double subsidence = 0.3;                             ///< lambda in [0, 1] (eq. 2.6)
  CoralParams coral;
  GridSpec grid;
};

/// @brief Names of the resistance bands, in the order of IslandSketch::resistance.
inline constexpr std::array<std::string_view, 6> kResistanceBands = {"island", "beach", "lagoon", "reef", "fore_reef", "abyss"};

}  // namespace Atoll::island
