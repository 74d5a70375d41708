/// @file test_scene_document.cpp
/// @brief The scene document: its envelope and section registry, the migration of version 1
/// files, and the pipeline that runs its sections in order.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "atoll/core/Error.h"
#include "atoll/io/SceneFile.h"
#include "atoll/io/scene/Document.h"
#include "atoll/pipeline/SceneRun.h"

using namespace Atoll;
using nlohmann::json;

namespace {

std::string refusal(const std::string& text) {
  try {
    (void)io::parseDocument(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

json smallIsland() {
  json s = json::parse(io::sceneToJson(io::defaultScene()));
  s["island"]["grid"]["resolution"] = {48, 48};
  return s;
}

bool sameGrid(const Grid<float>& a, const Grid<float>& b) {
  return a.nx() == b.nx() && a.ny() == b.ny() && std::equal(a.values().begin(), a.values().end(), b.values().begin());
}

}  // namespace

TEST(SceneDocument, RefusesUnknownSectionsAndVersionsNamingThePath) {
  EXPECT_EQ(refusal(R"({"version": 99, "erosion": {}})"), "version: scene version 99 is not supported (this Atoll reads 1 to 2)");
  EXPECT_EQ(refusal(R"({"eroison": {}, "erosion": {}})")
                .rfind("eroison: unknown section or key (known: schema, version, seed, island, erosion, ecosystem)", 0),
            0u);
  EXPECT_EQ(refusal(R"({"erosion": 5})"), "erosion: must be an object, got number 5");
  EXPECT_EQ(refusal(R"({"schema": "other"})"), "schema: must be \"atoll.scene\", got string \"other\"");
  EXPECT_EQ(refusal(R"({"seed": -1})"), "seed: must be a non-negative integer, got number -1");
  EXPECT_EQ(refusal("[]"), "scene: must be a JSON object, got array");
}

TEST(SceneDocument, EverySectionOfTheRegistryIsKnownAndOrdered) {
  std::vector<std::string> names;
  for (const io::SectionKind& k : io::sceneSections()) names.emplace_back(k.name);
  EXPECT_EQ(names, (std::vector<std::string>{"island", "erosion", "ecosystem"}));
  const io::SceneDocument d = io::parseDocument(R"({"erosion": {}, "island": {"rings": []}})");
  EXPECT_EQ(d.present(), (std::vector<std::string>{"island", "erosion"}));  // registry order, not file order
  EXPECT_EQ(d.fileVersion, io::kSceneVersion);                              // a document without a version is a current one
}

// Version 1 ignored the document's seed in the erosion section; version 2 uses it. An old file
// keeps its results: the migration pins the preset's seed.
TEST(SceneDocument, AVersion1FileIsMigratedAndGivesItsOldResults) {
  const std::string v1 = readFile(std::string(ATOLL_SOURCE_DIR) + "/tests/data/scenes/v1_seed_and_erosion.json");
  const io::SceneDocument d = io::parseDocument(v1);
  EXPECT_EQ(d.fileVersion, 1);
  ASSERT_TRUE(d.seed);
  EXPECT_EQ(*d.seed, 7u);
  EXPECT_EQ(d.section("erosion")["seed"], 0);  // the rain preset's seed (ErosionParams' default)

  json asOld = json::parse(v1);  // what version 1 ran: the section without the document's seed
  asOld.erase("seed");
  asOld["version"] = 2;
  json asNew = json::parse(v1);  // the same content read as version 2: the document's seed 7
  asNew["version"] = 2;
  const auto migrated = pipeline::runErosionScene(v1);
  const auto old = pipeline::runErosionScene(asOld.dump());
  const auto now = pipeline::runErosionScene(asNew.dump());
  EXPECT_TRUE(sameGrid(*migrated.height, *old.height));
  EXPECT_FALSE(sameGrid(*migrated.height, *now.height));
  EXPECT_EQ(json::parse(now.sceneJson)["erosion"]["seed"], 7);
}

TEST(SceneDocument, MigratingACurrentDocumentChangesNothingButTheVersion) {
  const json d = smallIsland();
  EXPECT_EQ(io::migrateScene(d, io::kSceneVersion), d);
  EXPECT_THROW(io::migrateScene(d, 0), InputError);
}

TEST(Pipeline, RunsTheIslandThenErodesItsHeights) {
  json s = smallIsland();
  s["erosion"] = {{"preset", "rain"}, {"terrain", {{"initial", "island"}}}, {"particles", 200}, {"iterations", 1}};
  const pipeline::SceneResults r = pipeline::runScene(io::parseDocument(s.dump()));
  EXPECT_EQ(r.ran, (std::vector<std::string>{"island", "erosion"}));
  ASSERT_TRUE(r.island && r.erosion && r.erosion->height);
  // The erosion started from the island's heights: same grid, changed where particles ran.
  EXPECT_EQ(r.erosion->height->nx(), r.island->height.nx());
  EXPECT_FALSE(sameGrid(*r.erosion->height, r.island->height));
  // The same section run alone on the same scene gives the same terrain.
  const auto alone = pipeline::runErosionScene(s.dump());
  EXPECT_TRUE(sameGrid(*alone.height, *r.erosion->height));
  // Zero particles: the erosion returns the island's heights unchanged.
  s["erosion"]["particles"] = 0;
  EXPECT_TRUE(sameGrid(*pipeline::runErosionScene(s.dump()).height, r.island->height));
}

TEST(Pipeline, AnIslandLinkWithoutAnIslandSectionIsRefused) {
  const json s = {{"erosion", {{"terrain", {{"initial", "island"}}}}}};
  try {
    (void)pipeline::runErosionScene(s.dump());
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "erosion.terrain.initial: 'island' needs an \"island\" section in the scene");
  }
  EXPECT_THROW((void)pipeline::runScene(io::parseDocument("{}")), InputError);
}

TEST(Pipeline, CheckSceneReportsEverySection) {
  json s = smallIsland();
  s["erosion"] = {{"preset", "karst"}};
  const auto lines = pipeline::checkScene(io::parseDocument(s.dump()));
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].rfind("island (grid 48x48", 0), 0u);
  EXPECT_EQ(lines[1], "erosion section (preset 'karst' on a binary_voxels terrain)");
}
