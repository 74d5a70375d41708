#pragma once
/// @file Region.h
/// @brief The regions (labels) of a coral reef island, centre outwards. Defined once here;
/// Python reads them through the bindings (atoll.REGIONS) and docs/regions.md lists them.
#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace Atoll::island {

/// @brief Region label of a terrain sample, ordered from the island centre outwards.
enum class Region : std::uint8_t {
  Island = 0,     ///< the volcanic island body, inside the coastline ring
  Beach = 1,      ///< between the coastline and the beach ring
  Lagoon = 2,     ///< between the beach ring and the lagoon ring
  BackReef = 3,   ///< inner part of the reef band, behind the crest
  ReefCrest = 4,  ///< outer part of the reef band, just below the water level
  ForeReef = 5,   ///< slope from the reef ring down to the abyss ring
  Abyss = 6,      ///< deep sea beyond the abyss ring
};

inline constexpr int kRegionCount = 7;

/// @brief Region names as they appear in files, attributes and the UI.
inline constexpr std::array<std::string_view, kRegionCount> kRegionNames = {"island",     "beach",     "lagoon", "back_reef",
                                                                            "reef_crest", "fore_reef", "abyss"};

/// @brief Display colours (linear RGB 0..1) for previews and default materials.
inline constexpr std::array<std::array<float, 3>, kRegionCount> kRegionColours = {{
    {0.20f, 0.32f, 0.10f},  // island: vegetation over volcanic rock
    {0.85f, 0.76f, 0.52f},  // beach: sand
    {0.35f, 0.80f, 0.78f},  // lagoon: turquoise shallow sand
    {0.62f, 0.70f, 0.45f},  // back reef
    {0.85f, 0.55f, 0.45f},  // reef crest: living coral
    {0.25f, 0.45f, 0.55f},  // fore reef
    {0.04f, 0.10f, 0.25f},  // abyss
}};

/// @brief The rings of the top-view sketch, centre outwards. Ring k is the outer boundary of
/// the band x~ in [k, k+1) (eq. 2.1); the 'reef' band holds back reef and reef crest.
inline constexpr int kRingCount = 5;
inline constexpr std::array<std::string_view, kRingCount> kRingNames = {"island", "beach", "lagoon", "reef", "abyss"};

/// @brief Ring index of a ring name, if it is one.
inline std::optional<int> ringIndex(std::string_view name) {
  for (int k = 0; k < kRingCount; ++k)
    if (kRingNames[static_cast<std::size_t>(k)] == name) return k;
  return std::nullopt;
}

}  // namespace Atoll::island
