// atoll: command-line front end of the Atoll engine.
//   atoll island [SCENE.json] [-o DIR] [-r N] [--maps]    generate an island (and its terrain maps) and write its files
//   atoll scene --default                                 print the built-in default scene
//   atoll validate SCENE.json                             check a scene file and report the first problem
//   atoll erode [SCENE.json] [-p NAME] [-o DIR] [--maps]  erode a terrain (preset's or the scene's) and write it
//   atoll presets                                          list the erosion presets
//   atoll ecosystem [SCENE.json] [-o DIR] [--stem NAME]   grow a scene's ecosystem (default scene if none) and write it
//   atoll run SCENE.json [-o DIR] [--stem NAME]           run every section of a scene in order and write them
#include <tbb/global_control.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"
#include "atoll/io/EcosystemFiles.h"
#include "atoll/io/ErosionFiles.h"
#include "atoll/io/IslandFiles.h"
#include "atoll/io/JsonFields.h"
#include "atoll/io/Presets.h"
#include "atoll/io/SceneFile.h"
#include "atoll/io/TerrainMaps.h"
#include "atoll/io/scene/EcosystemSection.h"
#include "atoll/island/IslandGenerator.h"
#include "atoll/pipeline/EcosystemRun.h"
#include "atoll/pipeline/SceneRun.h"

namespace {

std::string readTextFile(const std::string& path);
void printErosion(const Atoll::erosion::ErosionOutcome& o, double seconds);
void printEcosystem(const Atoll::io::EcosystemOutcome& o, double seconds);

Atoll::io::Scene sceneFrom(const std::string& path) {
  return path.empty() ? Atoll::io::defaultScene() : Atoll::io::parseScene(readTextFile(path));
}

// The terrain maps' paths (io/TerrainMaps.h), one a line, in file-name order, as `label` lines.
void printMaps(const std::map<std::string, std::string>& paths, const char* label) {
  std::vector<std::string> sorted;
  for (const auto& [key, path] : paths) sorted.push_back(path);
  std::sort(sorted.begin(), sorted.end());
  for (const std::string& p : sorted) std::printf("  %s%s\n", label, p.c_str());
}

int runIsland(const std::string& scenePath, const std::string& outDir, std::optional<int> resolution, const std::string& stem,
              bool maps) {
  Atoll::io::Scene scene = sceneFrom(scenePath);
  if (resolution) scene.island.grid.nx = scene.island.grid.ny = *resolution;
  const auto t0 = std::chrono::steady_clock::now();
  const Atoll::island::IslandFields island = Atoll::island::generateIsland(scene.island);  // validates before any file
  const auto t1 = std::chrono::steady_clock::now();
  const std::string sceneJson = Atoll::io::sceneToJson(scene);
  const Atoll::io::IslandFilePaths paths = Atoll::io::writeIslandFiles(island, outDir, stem, &sceneJson);
  const double ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  std::printf("island %dx%d generated in %.1f ms from %s\n", island.height.nx(), island.height.ny(), ms,
              scenePath.empty() ? "the built-in default scene" : scenePath.c_str());
  std::printf("  fields : %s\n  preview: %s\n  mesh   : %s\n  scene  : %s\n", paths.exr.c_str(), paths.png.c_str(),
              paths.ply.c_str(), paths.scene.c_str());
  if (maps) printMaps(Atoll::io::writeTerrainMaps({&island.height, &island.regions}, outDir, stem), "map    : ");
  return 0;
}

std::string readTextFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw Atoll::IoError("cannot read scene file '" + path + "': it is a folder");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Atoll::IoError("cannot read scene file '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Atoll::IoError("cannot read scene file '" + path + "'");
  return ss.str();
}

int runErode(const std::string& scenePath, const std::optional<std::string>& preset, const std::string& outDir,
             std::optional<int> particles, std::optional<int> iterations, bool maps) {
  const std::string text = scenePath.empty() ? std::string("{}") : readTextFile(scenePath);
  nlohmann::json scene = Atoll::io::json_fields::parseJsonText(text);
  if (!scene.is_object()) throw Atoll::InputError("scene", std::string("must be a JSON object, got ") + scene.type_name());
  if (!scene.contains("erosion")) scene["erosion"] = nlohmann::json::object();
  if (!scene["erosion"].is_object())
    throw Atoll::InputError("erosion", std::string("must be an object, got ") + scene["erosion"].type_name());
  if (preset) scene["erosion"]["preset"] = *preset;
  if (particles) scene["erosion"]["particles"] = *particles;
  if (iterations) scene["erosion"]["iterations"] = *iterations;
  const auto t0 = std::chrono::steady_clock::now();
  const Atoll::erosion::ErosionOutcome o = Atoll::pipeline::runErosionScene(scene.dump());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  printErosion(o, s);
  if (maps && !o.height)
    throw Atoll::InputError("--maps",
                            "maps need a height field, and the '" + o.preset + "' run eroded a " + o.representation + " terrain");
  const std::string stem = o.preset.empty() ? "eroded" : o.preset;
  const std::vector<std::string> written = Atoll::io::writeErosionFiles(o, outDir, stem);
  for (const std::string& p : written) std::printf("  wrote %s\n", p.c_str());
  if (maps)
    printMaps(
        Atoll::io::writeTerrainMaps(
            {&*o.height, nullptr, o.erosion ? &*o.erosion : nullptr, o.deposition ? &*o.deposition : nullptr}, outDir, stem),
        "wrote ");
  return 0;
}

// What an erosion run did: its particles and its matter balance.
void printErosion(const Atoll::erosion::ErosionOutcome& o, double seconds) {
  const double s = seconds;
  const auto& r = o.report;
  std::printf("erosion '%s' on %s: %llu particles (%llu could not be placed), %llu steps, %llu contacts in %.2f s\n",
              o.preset.c_str(), o.representation.c_str(), (unsigned long long)r.particles, (unsigned long long)r.skippedEmissions,
              (unsigned long long)r.steps, (unsigned long long)r.contacts, s);
  std::printf(
      "  matter: detached %.6g m3, carried from the source %.6g m3, deposited %.6g m3, in suspension %.6g m3, lost %.6g m3\n"
      "  asked of the terrain and not given (taken by other particles first, or no room) %.6g m3\n",
      r.detached, r.emitted, r.deposited, r.suspended, r.lost, r.notApplied);
  std::printf("  terrain volume %.9g -> %.9g m3 (balance error %.3g m3)%s\n", r.volumeBefore, r.volumeAfter, r.terrainBalance(),
              o.conservesMatter ? "" : "; this preset does not conserve matter by design (corrosion)");
}

// What an ecosystem run did: its iterations and the objects alive, by type.
void printEcosystem(const Atoll::io::EcosystemOutcome& o, double seconds) {
  const auto& env = o.environment;
  std::printf("ecosystem: %zu iterations on %dx%d samples in %.2f s (simulated time %.6g s), %zu objects alive\n",
              o.reports.size(), env.heights.nx(), env.heights.ny(), seconds, env.time, o.objects.size());
  std::vector<std::size_t> counts(o.definitions.types.size(), 0);
  for (const auto& obj : o.objects) ++counts.at(static_cast<std::size_t>(obj.type));
  for (std::size_t t = 0; t < counts.size(); ++t)
    if (counts[t]) std::printf("  %-16s %zu\n", o.definitions.types[t].name.c_str(), counts[t]);
}

// Grows the ecosystem of a scene file (the built-in default scene if none) and writes its files.
int runEcosystem(const std::string& scenePath, const std::string& outDir, const std::string& stem) {
  const std::string text = scenePath.empty() ? Atoll::io::defaultEcosystemSceneJson() : readTextFile(scenePath);
  const auto t0 = std::chrono::steady_clock::now();
  const Atoll::io::EcosystemOutcome o = Atoll::pipeline::runEcosystemScene(text);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s\n", scenePath.empty() ? "the built-in default scene (the default island at 128x128, the built-in definitions)"
                                        : scenePath.c_str());
  printEcosystem(o, s);
  for (const std::string& p : Atoll::io::writeEcosystemFiles(o, outDir, stem)) std::printf("  wrote %s\n", p.c_str());
  return 0;
}

// Checks every section of a scene file without running anything.
int runValidate(const std::string& path) {
  const Atoll::io::SceneDocument doc = Atoll::io::parseDocument(readTextFile(path));
  for (const std::string& line : Atoll::pipeline::checkScene(doc)) std::printf("%s: valid %s\n", path.c_str(), line.c_str());
  return 0;
}

// Runs every section of a scene file in order (the island, its erosion, its ecosystem) and writes
// each section's files: <stem>.exr/.png/.ply/.scene.json for the island, <stem>.eroded.* for
// erosion, <stem>.objects.json and <stem>.ecosystem.* / .currents.exr for the ecosystem.
int runScene(const std::string& path, const std::string& outDir, const std::string& stem) {
  const std::string text = readTextFile(path);
  const Atoll::io::SceneDocument doc = Atoll::io::parseDocument(text);
  const auto t0 = std::chrono::steady_clock::now();
  const Atoll::pipeline::SceneResults r = Atoll::pipeline::runScene(doc);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s: ran %zu section%s in %.2f s\n", path.c_str(), r.ran.size(), r.ran.size() == 1 ? "" : "s", s);
  if (r.island) {
    const std::string sceneJson = Atoll::io::sceneToJson(Atoll::io::sceneOf(doc));
    const Atoll::io::IslandFilePaths p = Atoll::io::writeIslandFiles(*r.island, outDir, stem, &sceneJson);
    std::printf("island %dx%d\n  fields : %s\n  preview: %s\n  mesh   : %s\n  scene  : %s\n", r.island->height.nx(),
                r.island->height.ny(), p.exr.c_str(), p.png.c_str(), p.ply.c_str(), p.scene.c_str());
  }
  if (r.erosion) {
    printErosion(*r.erosion, s);
    for (const std::string& p : Atoll::io::writeErosionFiles(*r.erosion, outDir, stem + ".eroded"))
      std::printf("  wrote %s\n", p.c_str());
  }
  if (r.ecosystem) {
    printEcosystem(*r.ecosystem, s);
    for (const std::string& p : Atoll::io::writeEcosystemFiles(*r.ecosystem, outDir, stem))
      std::printf("  wrote %s\n", p.c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Atoll: coral reef islands and underwater terrains from sketches"};
  app.require_subcommand(1);
  int threads = 0;
  app.add_option("-j,--threads", threads, "Worker threads (default: all cores); results do not depend on it")
      ->check(CLI::Range(1, 1024));

  std::string scenePath, outDir = "output", stem = "island";
  std::optional<int> resolution;
  auto* island = app.add_subcommand("island", "Generate a coral reef island from a scene file (default scene if none)");
  island->add_option("scene", scenePath, "Scene file (JSON, docs/scene-file.md)");
  island->add_option("-o,--out", outDir, "Output folder")->capture_default_str();
  island->add_option("--stem", stem, "Base name of the output files")->capture_default_str();
  island->add_option("-r,--resolution", resolution, "Override the grid resolution (samples per side)")
      ->check(CLI::Range(2, Atoll::limits::kMaxGridSide));
  bool islandMaps = false;
  island->add_flag("--maps", islandMaps,
                   "Also write the heightmap, region masks and flow map for Gaea, World Machine and Houdini (docs/maps.md)");

  auto* scene = app.add_subcommand("scene", "Print a scene file");
  bool printDefault = false;
  scene->add_flag("--default", printDefault, "Print the built-in default scene")->required();

  std::string validatePath;
  auto* validate = app.add_subcommand("validate", "Check a scene file");
  validate->add_option("scene", validatePath, "Scene file")->required();

  std::string erodeScene, erodeOut = "output";
  std::optional<std::string> erodePreset;
  std::optional<int> erodeParticles, erodeIterations;
  auto* erode = app.add_subcommand("erode", "Erode a terrain with particles (thesis ch. 5)");
  erode->add_option("scene", erodeScene, "Scene file with an \"erosion\" section (docs/erosion.md)");
  erode->add_option("-p,--preset", erodePreset, "Erosion preset (atoll presets lists them)")
      ->check(CLI::Validator(
          [](const std::string& v) { return v.empty() ? std::string("a preset name is needed") : std::string(); }, "NAME"));
  erode->add_option("-o,--out", erodeOut, "Output folder")->capture_default_str();
  erode->add_option("--particles", erodeParticles, "Particles per iteration (overrides the preset; 0: the terrain as built)")
      ->check(CLI::Range(0, Atoll::limits::kMaxParticlesPerIteration));
  erode->add_option("--iterations", erodeIterations, "Iterations (overrides the preset; 0: the terrain as built)")
      ->check(CLI::Range(0, Atoll::limits::kMaxIterations));
  bool erodeMaps = false;
  erode->add_flag("--maps", erodeMaps,
                  "Also write the heightmap and the erosion, sediment, change and flow maps of a height-field result "
                  "(docs/maps.md)");
  auto* presets = app.add_subcommand("presets", "List the erosion presets");

  std::string ecoScene, ecoOut = "output", ecoStem = "scene";
  auto* eco = app.add_subcommand(
      "ecosystem", "Grow the ecosystem of a scene (thesis ch. 3; the default island with the built-in definitions if none)");
  eco->add_option("scene", ecoScene, "Scene file with an \"ecosystem\" section (docs/scene-file.md)");
  eco->add_option("-o,--out", ecoOut, "Output folder")->capture_default_str();
  eco->add_option("--stem", ecoStem, "Base name of the output files")->capture_default_str();

  std::string runPath, runOut = "output", runStem = "scene";
  auto* run = app.add_subcommand(
      "run", "Run every section of a scene file in order (island, erosion, then ecosystem) and write the results");
  run->add_option("scene", runPath, "Scene file (docs/scene-file.md)")->required();
  run->add_option("-o,--out", runOut, "Output folder")->capture_default_str();
  run->add_option("--stem", runStem, "Base name of the output files")->capture_default_str();

  CLI11_PARSE(app, argc, argv);
  // A full disk or a file-size limit makes writes fail (and the run clean up) instead of
  // killing the process half-way through a file.
  std::signal(SIGXFSZ, SIG_IGN);
  std::optional<tbb::global_control> threadLimit;
  if (threads > 0) threadLimit.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  try {
    if (*island) return runIsland(scenePath, outDir, resolution, stem, islandMaps);
    if (*erode) return runErode(erodeScene, erodePreset, erodeOut, erodeParticles, erodeIterations, erodeMaps);
    if (*presets) {
      for (const std::string& name : Atoll::io::erosionPresetNames()) {
        const auto preset = nlohmann::json::parse(Atoll::io::erosionPresetJson(name));
        std::printf("%-11s %-16s %s\n", name.c_str(), preset["terrain"]["representation"].get<std::string>().c_str(),
                    preset["description"].get<std::string>().c_str());
      }
      return 0;
    }
    if (*scene) {
      std::cout << Atoll::io::sceneToJson(Atoll::io::defaultScene()) << "\n";
      return 0;
    }
    if (*validate) return runValidate(validatePath);
    if (*eco) return runEcosystem(ecoScene, ecoOut, ecoStem);
    if (*run) return runScene(runPath, runOut, runStem);
  } catch (const Atoll::InputError& e) {
    std::fprintf(stderr, "atoll: error in scene: %s\n", e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "atoll: error: ran out of memory; use a smaller grid, fewer voxels or fewer particles\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "atoll: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
