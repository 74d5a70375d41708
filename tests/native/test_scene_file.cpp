// Scene files: round trip, defaults, and errors that name the JSON path.
#include <gtest/gtest.h>

#include "atoll/core/Error.h"
#include "atoll/io/SceneFile.h"
#include "atoll/island/IslandGenerator.h"

using namespace Atoll;

TEST(SceneFile, DefaultSceneRoundTrips) {
  const io::Scene a = io::defaultScene();
  const std::string text = io::sceneToJson(a);
  const io::Scene b = io::parseScene(text);
  EXPECT_EQ(io::sceneToJson(b), text);
  const auto fa = island::generateIsland(a.island), fb = island::generateIsland(b.island);
  EXPECT_EQ(fa.height.values(), fb.height.values());
}

TEST(SceneFile, DefaultSceneHasEveryRegion) {
  io::Scene s = io::defaultScene();
  s.island.grid.nx = s.island.grid.ny = 128;
  const auto f = island::generateIsland(s.island);
  std::array<int, island::kRegionCount> counts{};
  for (auto r : f.regions.values()) ++counts[r];
  for (int k = 0; k < island::kRegionCount; ++k) EXPECT_GT(counts[k], 0) << island::kRegionNames[k];
}

namespace {
std::string errorOf(const std::string& json) {
  try {
    io::parseScene(json);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(SceneFile, ErrorsNameThePath) {
  EXPECT_NE(errorOf("{not json").find("scene: is not valid JSON"), std::string::npos);
  EXPECT_NE(errorOf(R"({"island": {"rings": []}})").find("ring 'island' is missing"), std::string::npos);
  EXPECT_NE(errorOf(R"({"version": 9, "island": {}})").find("version 9 is not supported"), std::string::npos);
  EXPECT_NE(errorOf(R"({"island": {}, "colour": 1})").find("colour: unknown section or key"), std::string::npos);
  EXPECT_NE(errorOf(R"({"island": {"rings": [{"region": "moat", "points": []}]}})").find("'moat' is not a ring"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"island": {"rings": [{"region": "island", "points": [[0, "a"]]}]}})")
                .find("island.rings[0].points[0][1]: must be a number"),
            std::string::npos);
  EXPECT_THROW(io::loadScene("/nonexistent/scene.json"), IoError);
}
