// Inputs that once crashed, hung or exhausted the engine: each is refused before any work with an
// InputError naming the JSON path, and quickly. Outputs are atomic.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "TempDir.h"
#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"
#include "atoll/io/SceneFile.h"
#include "atoll/io/StagedFiles.h"
#include "atoll/island/IslandGenerator.h"
#include "atoll/pipeline/SceneRun.h"

using namespace Atoll;
using nlohmann::json;

namespace {

// The message of the InputError that `f` throws ("no error" if none), and how long it took.
template <class F>
std::string refusal(F&& f, double* seconds = nullptr) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string message = "no error";
  try {
    f();
  } catch (const InputError& e) {
    message = e.what();
  }
  if (seconds) *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return message;
}

json defaultScene() { return json::parse(io::sceneToJson(io::defaultScene())); }

std::string islandRefusal(const json& scene) {
  return refusal([&] { island::islandGrid(io::parseScene(scene.dump()).island); });
}

std::string erosionRefusal(const json& scene, double* seconds = nullptr) {
  return refusal([&] { pipeline::runErosionScene(scene.dump()); }, seconds);
}

bool startsWith(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

}  // namespace

TEST(Limits, ClampedIndicesNeverOverflow) {
  EXPECT_EQ(limits::clampedFloor(std::nan(""), 0, 9), 0);
  EXPECT_EQ(limits::clampedFloor(1e300, 0, 9), 9);
  EXPECT_EQ(limits::clampedFloor(-1e300, 0, 9), 0);
  EXPECT_EQ(limits::clampedFloor(3.7, 0, 9), 3);
  EXPECT_EQ(limits::clampedCeil(3.2, 0, 9), 4);
  EXPECT_EQ(limits::clampedCeil(INFINITY, 2, 9), 9);
  EXPECT_EQ(limits::clampedCeil(-INFINITY, 2, 9), 2);
}

TEST(Limits, CoordinatesAndLengthsNameTheFieldAndValue) {
  EXPECT_EQ(refusal([] { limits::requireCoordinate(2e7, "x"); }), "x: must be within ±1e+07 m (the world's extent), got 2e+07");
  EXPECT_EQ(refusal([] { limits::requireLength(0.0, "w"); }), "w: must be in (0, 2e+07] m, got 0");
  EXPECT_EQ(refusal([] { limits::requireLength(0.0, "w", true); }), "no error");
  EXPECT_NE(refusal([] { limits::requireMemory(1e30, "f", "a thing"); }).find("f: a thing would need about 1e+21 GB"),
            std::string::npos);
}

TEST(IslandLimits, HugeCoordinatesAreRefusedNamingThePath) {
  json s = defaultScene();
  s["island"]["grid"]["center"] = {1e308, 1e308};
  EXPECT_TRUE(startsWith(islandRefusal(s), "island.grid.center[0]: ")) << islandRefusal(s);
  EXPECT_NE(islandRefusal(s).find("1e+308"), std::string::npos);

  s = defaultScene();
  s["island"]["rings"][0]["points"][0][0] = 1e307;
  EXPECT_TRUE(startsWith(islandRefusal(s), "island.rings[0].points[0][0]: ")) << islandRefusal(s);

  // Within what a JSON reader accepts but outside the world: the engine's own check.
  s = defaultScene();
  s["island"]["wind"][0]["points"][1] = {1.5e7, 0.0};
  EXPECT_TRUE(startsWith(islandRefusal(s), "island.wind[0].points[1][0]: must be within ±1e+07 m")) << islandRefusal(s);

  for (double far : {1e13, 1e15, 1e18}) {
    s = defaultScene();
    s["island"]["rings"][2]["points"][3] = {far, far};
    EXPECT_TRUE(startsWith(islandRefusal(s), "island.rings[2].points[3][0]: ")) << islandRefusal(s);
  }
}

TEST(IslandLimits, WindWidthsThatWouldCrashOrExhaustAreRefused) {
  json s = defaultScene();
  s["island"]["wind"][0]["width"] = 1e308;
  EXPECT_TRUE(startsWith(islandRefusal(s), "island.wind[0].width: ")) << islandRefusal(s);
  s["island"]["wind"][0]["width"] = 1e-5;  // 1.5e9 samples
  double seconds = 0.0;
  const std::string m = refusal([&] { island::generateIsland(io::parseScene(s.dump()).island); }, &seconds);
  EXPECT_TRUE(startsWith(m, "island.wind[0].width: 1e-05 m samples the")) << m;
  EXPECT_LT(seconds, 1.0);
}

TEST(IslandLimits, GridsBeyondTheLimitsAreRefusedBeforeAnyWork) {
  json s = defaultScene();
  s["island"]["grid"]["resolution"] = 16384;
  EXPECT_TRUE(startsWith(islandRefusal(s), "island.grid.resolution: each side must be in [2, 8192]")) << islandRefusal(s);
  s["island"]["grid"]["resolution"] = 512;
  s["island"]["grid"]["size"] = 1e9;
  EXPECT_TRUE(startsWith(islandRefusal(s), "island.grid.size[0]: ")) << islandRefusal(s);
}

TEST(DocumentLimits, DeepNestingIsRefusedWithoutRecursing) {
  const std::string deep(100000, '[');
  const std::string text = R"({"junk": )" + deep + std::string(100000, ']') + R"(, "island": {}})";
  const std::string m = refusal([&] { io::parseScene(text); });
  EXPECT_TRUE(startsWith(m, "scene: is nested deeper than 64 levels at line 1, column")) << m;

  std::string objects = R"({"erosion": {"particle": )";
  for (int k = 0; k < 100000; ++k) objects += R"({"a": )";
  objects += "1" + std::string(100000, '}') + "}}";
  EXPECT_TRUE(startsWith(refusal([&] { pipeline::runErosionScene(objects); }), "scene: is nested deeper than 64"));

  // 64 levels are fine for the reader (the section then names the unknown key).
  std::string ok = R"({"island": {"x": )";
  for (int k = 0; k < 61; ++k) ok += "[";
  ok += std::string(61, ']') + "}}";
  EXPECT_TRUE(startsWith(refusal([&] { io::parseScene(ok); }), "island.x: unknown key")) << refusal([&] { io::parseScene(ok); });
}

TEST(DocumentLimits, NumbersNoDoubleHoldsAndDuplicateKeysAreRefusedWithTheirPosition) {
  EXPECT_EQ(refusal([] { io::parseScene(R"({"island": {"water_level": 1e400}})"); }),
            "scene: the number 1e400 at line 1, column 28 is too large for a double");
  EXPECT_EQ(refusal([] { io::parseScene(R"({"island": {"water_level": 1, "water_level": 2}})"); }),
            "island.water_level: is given twice");
  EXPECT_EQ(refusal([] { io::parseScene(R"({"island": {"rings": [{"region": "island", "region": "beach"}]}})"); }),
            "island.rings[0].region: is given twice");
  // A list longer than any stroke is refused while it is read, at its 100001st element: what
  // follows is never parsed, so a syntax error after it (which a reader of the whole document
  // would report first) goes unseen.
  std::string ring = R"({"island": {"rings": [{"region": "island", "points": [)";
  for (int k = 0; k < 100001; ++k) ring += "[1, 2],";
  const std::string refused = "island.rings[0].points: has 100001 or more elements, at most 100000 (the most points of a stroke)";
  EXPECT_EQ(refusal([&] { io::parseScene(ring + "[1, 2]]}]}}"); }), refused);
  for (int k = 0; k < 1000; ++k) ring += "[1, 2],";
  EXPECT_EQ(refusal([&] { io::parseScene(ring + "[1, 2] @ not JSON"); }), refused);
  EXPECT_TRUE(startsWith(refusal([&] { io::parseScene(R"({"island": {"rings": [[1, 2] @ not JSON)"); }), "scene: "))
      << "the same error where the list is short is a syntax error";
  const std::string big(limits::kMaxDocumentBytes + 1, ' ');
  EXPECT_TRUE(startsWith(refusal([&] { io::parseScene(big); }), "scene: is 67108865 bytes long, at most 67108864"));
}

TEST(ErosionLimits, WrongKindsBecomeSceneErrorsNamingThePath) {
  EXPECT_EQ(erosionRefusal(json::parse(R"({"erosion": {"flow": 5}})")), "erosion.flow: must be an object, got number 5");
  EXPECT_EQ(erosionRefusal(json::parse(R"({"erosion": {"flow": {"air": 5}}})")),
            "erosion.flow.air: must be an object or null, got number 5");
  EXPECT_EQ(erosionRefusal(json::parse(R"({"eroison": {}, "erosion": {}})")).substr(0, 30), "eroison: unknown section or ke");
  EXPECT_EQ(erosionRefusal(json::parse(R"({"version": 99, "erosion": {}})")).substr(0, 30), "version: scene version 99 is n");
}

TEST(ErosionLimits, WorkIsBoundedByTheInputsSizeNotByACoordinate) {
  // A flow stroke reaching y = 2^31 - 1 on a 24 x 24 terrain ran for minutes.
  json s = {
      {"erosion",
       {{"preset", "rain"},
        {"terrain", {{"cells", {24, 24}}}},
        {"flow",
         {{"air", {{"kind", "strokes"}, {"strokes", {{{"points", {{0, 0, 10}, {10, 2147483647.0, 10}}}, {"width", 5}}}}}}}}}}};
  double seconds = 0.0;
  std::string m = erosionRefusal(s, &seconds);
  EXPECT_TRUE(startsWith(m, "erosion.flow.air.strokes[0].points[1][1]: ")) << m;
  EXPECT_LT(seconds, 1.0);
  // Inside the limits of a coordinate, the stroke's length over its width still bounds the work.
  s["erosion"]["flow"]["air"]["strokes"][0]["points"][1][1] = 9e6;
  s["erosion"]["flow"]["air"]["strokes"][0]["width"] = 1.0;
  m = erosionRefusal(s, &seconds);
  EXPECT_TRUE(startsWith(m, "erosion.flow.air.strokes[0].width: 1 m samples the")) << m;
  EXPECT_LT(seconds, 1.0);
}

TEST(ErosionLimits, RunsBeyondTheLimitsAreRefusedBeforeTheyStart) {
  auto rain = [](json overrides) {
    json s = {{"erosion", {{"preset", "rain"}, {"terrain", {{"cells", {24, 24}}}}}}};
    s["erosion"].merge_patch(overrides);
    return s;
  };
  EXPECT_TRUE(startsWith(erosionRefusal(rain({{"iterations", 1000000}})), "erosion.iterations: must be in [0, 1e4]"));
  EXPECT_TRUE(startsWith(erosionRefusal(rain({{"particles", 10000000}})), "erosion.particles: must be in [0, 1e6]"));
  EXPECT_TRUE(
      startsWith(erosionRefusal(rain({{"particles", 100000}, {"iterations", 1000}})), "erosion.particles: must be at most 1e7"));
  EXPECT_TRUE(startsWith(erosionRefusal(rain({{"particles", -5}})), "erosion.particles: must be in [0, 1e6]"));
  EXPECT_TRUE(startsWith(erosionRefusal(rain({{"terrain", {{"cell_size", 1e308}}}})), "erosion.terrain.cell_size: "));
  EXPECT_TRUE(startsWith(erosionRefusal(rain({{"terrain", {{"cell_size", 1e6}}}})), "erosion.terrain.cell_size: 1e+06 m cells"));
  EXPECT_TRUE(startsWith(erosionRefusal(rain({{"terrain", {{"cells", {100000, 100000}}}}})),
                         "erosion.terrain.cells[0]: must be in [2, 8192]"));

  // A radius covering the whole terrain makes every contact cost every voxel.
  json wind = {{"erosion", {{"preset", "wind"}, {"particles", 100000}, {"iterations", 10}, {"particle", {{"radius", 5.0}}}}}};
  EXPECT_TRUE(startsWith(erosionRefusal(wind), "erosion.particle.radius: 2e+09 ground contacts at most")) << erosionRefusal(wind);

  json fluids = {{"erosion", {{"preset", "underwater"}, {"terrain", {{"cells", {24, 24}}}}}}};
  fluids["erosion"]["flow"] = {{"water", {{"kind", "stable_fluids"}, {"inflow", {1, 0, 0}}, {"cells", {2000, 2000, 200}}}}};
  EXPECT_TRUE(startsWith(erosionRefusal(fluids), "erosion.flow.water.cells[0]: must be in [2, 256]")) << erosionRefusal(fluids);
  fluids["erosion"]["flow"]["water"]["cells"] = {16, 16, 8};
  fluids["erosion"]["flow"]["water"]["steps"] = 2000000000;
  EXPECT_TRUE(startsWith(erosionRefusal(fluids), "erosion.flow.water.steps: must be in [1, 10000]")) << erosionRefusal(fluids);
}

TEST(ErosionLimits, CheckingASceneFindsWhatARunWouldRefuse) {
  // Terrain, emitter and flow problems are found without running a particle.
  json s = {{"erosion", {{"preset", "rain"}, {"terrain", {{"cells", {24, 24}}}}}}};
  EXPECT_EQ(refusal([&] { pipeline::checkErosionScene(s.dump()); }), "no error");
  s["erosion"]["terrain"]["cells"] = {100000, 24};
  EXPECT_TRUE(startsWith(refusal([&] { pipeline::checkErosionScene(s.dump()); }), "erosion.terrain.cells[0]: "));
  s["erosion"]["terrain"]["cells"] = {24, 24};
  s["erosion"]["emitter"] = {{"kind", "source"}, {"position", {5, 5}}, {"jitter", -1}};
  EXPECT_TRUE(startsWith(refusal([&] { pipeline::checkErosionScene(s.dump()); }), "erosion.emitter.jitter: "));
  const erosion::ErosionOutcome ok = pipeline::checkErosionScene(R"({"erosion": {"preset": "karst"}})");
  EXPECT_EQ(ok.representation, "binary_voxels");
  EXPECT_EQ(ok.report.particles, 0u);
}

TEST(ErosionLimits, EngineObjectsErrorsAreNamedAtTheirScenePath) {
  json s = {{"erosion",
             {{"preset", "rain"},
              {"terrain", {{"cells", {24, 24}}}},
              {"emitter", {{"kind", "source"}, {"position", {5, 5}}, {"jitter", -1}}}}}};
  EXPECT_TRUE(startsWith(erosionRefusal(s), "erosion.emitter.jitter: ")) << erosionRefusal(s);
}

TEST(StagedFiles, AFailedRunLeavesTheFolderAsItWas) {
  Atoll::testing::TempDir dir;
  const std::string folder = dir.file("out");
  {
    io::StagedFiles staged(folder);
    io::writeTextFile(staged.stage("a.txt"), "half");
    // no commit: the run failed
  }
  EXPECT_FALSE(std::filesystem::exists(folder)) << "the folder it created is removed again";

  std::filesystem::create_directories(folder);
  io::writeTextFile(folder + "/keep.txt", "old");
  {
    io::StagedFiles staged(folder);
    io::writeTextFile(staged.stage("keep.txt"), "new");
  }
  std::ifstream in(folder + "/keep.txt");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(text, "old");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(folder), {}), 1);

  {
    io::StagedFiles staged(folder);
    io::writeTextFile(staged.stage("keep.txt"), "new");
    io::writeTextFile(staged.stage("b.txt"), "b");
    staged.commit();
  }
  std::ifstream again(folder + "/keep.txt");
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(again)), {}), "new");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(folder), {}), 2);
}

TEST(StagedFiles, ATargetThatIsAFolderIsRefusedBeforeAnythingIsWritten) {
  Atoll::testing::TempDir dir;
  std::filesystem::create_directories(dir.file("out/island.ply"));
  io::StagedFiles staged(dir.file("out"));
  EXPECT_THROW(staged.stage("island.ply"), IoError);
  EXPECT_THROW(io::writeTextFile(dir.file("out/island.ply"), "x"), IoError);
}
