/// @file fuzz_island.cpp
/// @brief libFuzzer target: scene -> validated sketch -> island. Grids larger than 96 x 96
/// samples are reduced to at most 96 per axis (every other field kept) before generateIsland,
/// so that an input's cost is its geometry, not its resolution.
#include <algorithm>

#include "FuzzCommon.h"
#include "atoll/io/SceneFile.h"
#include "atoll/island/IslandGenerator.h"

namespace {
constexpr int kMaxSamples = 96;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string text = AtollFuzz::text(data, size);
  AtollFuzz::refusing([&] {
    Atoll::io::Scene scene = Atoll::io::parseScene(text);
    Atoll::island::validateSketch(scene.island);
    const Atoll::GridGeometry g = Atoll::island::islandGrid(scene.island);
    if (double(g.nx) * double(g.ny) > double(kMaxSamples) * kMaxSamples) {
      scene.island.grid.nx = std::min(scene.island.grid.nx, kMaxSamples);
      scene.island.grid.ny = std::min(scene.island.grid.ny, kMaxSamples);
    }
    (void)Atoll::island::generateIsland(scene.island);
  });
  return 0;
}
