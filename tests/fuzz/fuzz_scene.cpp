/// @file fuzz_scene.cpp
/// @brief libFuzzer target: the scene document reader. Any text goes through io::parseScene
/// (and islandGrid on what it accepts) and erosion::resolveErosionScene.
#include "FuzzCommon.h"
#include "atoll/erosion/ErosionScene.h"
#include "atoll/io/SceneFile.h"
#include "atoll/island/IslandGenerator.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string text = AtollFuzz::text(data, size);
  AtollFuzz::refusing([&] {
    const Atoll::io::Scene scene = Atoll::io::parseScene(text);
    (void)Atoll::island::islandGrid(scene.island);
  });
  AtollFuzz::refusing([&] { (void)Atoll::erosion::resolveErosionScene(text); });
  return 0;
}
