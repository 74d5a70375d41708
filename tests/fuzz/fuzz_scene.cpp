/// @file fuzz_scene.cpp
/// @brief libFuzzer target: the scene document reader. Any text goes through io::parseScene
/// (and islandGrid on what it accepts) and pipeline::resolveErosionScene.
#include "FuzzCommon.h"
#include "atoll/io/SceneFile.h"
#include "atoll/island/IslandGenerator.h"
#include "atoll/pipeline/SceneRun.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string text = AtollFuzz::text(data, size);
  AtollFuzz::refusing([&] {
    const Atoll::io::Scene scene = Atoll::io::parseScene(text);
    (void)Atoll::island::islandGrid(scene.island);
  });
  AtollFuzz::refusing([&] { (void)Atoll::pipeline::resolveErosionScene(text); });
  return 0;
}
