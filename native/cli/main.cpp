// atoll: command-line front end of the Atoll engine.
//   atoll island [SCENE.json] [-o DIR] [--resolution N]   generate an island and write its files
//   atoll scene --default                                 print the built-in default scene
//   atoll validate SCENE.json                             check a scene file and report the first problem
//   atoll erode [SCENE.json] [--preset NAME] [-o DIR]     erode a terrain (preset's or the scene's) and write it
//   atoll presets                                          list the erosion presets
#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"
#include "atoll/erosion/ErosionScene.h"
#include "atoll/io/Exr.h"
#include "atoll/io/Ply.h"
#include "atoll/io/Presets.h"
#include "atoll/io/Vdb.h"
#include "atoll/io/IslandFiles.h"
#include "atoll/io/JsonFields.h"
#include "atoll/io/SceneFile.h"
#include "atoll/io/StagedFiles.h"
#include "atoll/island/IslandGenerator.h"

namespace {

std::string readTextFile(const std::string& path);

Atoll::io::Scene sceneFrom(const std::string& path) {
  return path.empty() ? Atoll::io::defaultScene() : Atoll::io::parseScene(readTextFile(path));
}

int runIsland(const std::string& scenePath, const std::string& outDir, std::optional<int> resolution, const std::string& stem) {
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
  return 0;
}

// Writes the outcome of an erosion run, all files or none; returns the paths written.
std::vector<std::string> writeErosion(const Atoll::erosion::ErosionOutcome& o, const std::string& dir, const std::string& stem) {
  Atoll::io::StagedFiles staged(dir);
  std::vector<std::string> paths;
  if (o.height) {
    paths.push_back(staged.target(stem + ".exr"));
    Atoll::io::writeExr(staged.stage(stem + ".exr"),
                        {{"height", &*o.height, nullptr}, {"erosion", &*o.erosion, nullptr}, {"deposition", &*o.deposition, nullptr}});
  } else if (o.density) {
    paths.push_back(staged.target(stem + ".vdb"));
    std::vector<std::pair<std::string, const Atoll::Grid3<float>*>> grids{{"density", &*o.density}};
    if (o.voxelErosion) grids.emplace_back("erosion", &*o.voxelErosion);
    if (o.voxelDeposition) grids.emplace_back("deposition", &*o.voxelDeposition);
    if (o.voxelMaterial) grids.emplace_back("material", &*o.voxelMaterial);
    Atoll::io::writeDensityVdb(staged.stage(stem + ".vdb"), grids);
  }
  Atoll::io::PlyMesh mesh;
  mesh.positions = o.mesh.positions;
  mesh.faceIndices = o.mesh.triangles;
  mesh.verticesPerFace = 3;
  if (!o.vertexErosion.empty()) {  // the mesh representation: how far each vertex moved [m]
    mesh.floatProperties.emplace_back("erosion", o.vertexErosion);
    mesh.floatProperties.emplace_back("deposition", o.vertexDeposition);
  }
  paths.push_back(staged.target(stem + ".ply"));
  Atoll::io::writePly(staged.stage(stem + ".ply"), mesh);
  paths.push_back(staged.target(stem + ".erosion.json"));
  Atoll::io::writeTextFile(staged.stage(stem + ".erosion.json"), o.sceneJson + "\n");
  staged.commit();
  return paths;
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
             std::optional<int> particles, std::optional<int> iterations) {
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
  const Atoll::erosion::ErosionOutcome o = Atoll::erosion::runErosionScene(scene.dump());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto& r = o.report;
  std::printf("erosion '%s' on %s: %llu particles (%llu could not be placed), %llu steps, %llu contacts in %.2f s\n",
              o.preset.c_str(), o.representation.c_str(), (unsigned long long)r.particles,
              (unsigned long long)r.skippedEmissions, (unsigned long long)r.steps, (unsigned long long)r.contacts, s);
  std::printf("  matter: detached %.6g m3, deposited %.6g m3, in suspension %.6g m3, lost %.6g m3, not applied %.6g m3\n",
              r.detached, r.deposited, r.suspended, r.lost, r.notApplied);
  std::printf("  terrain volume %.9g -> %.9g m3 (balance error %.3g m3)%s\n", r.volumeBefore, r.volumeAfter,
              r.terrainBalance(), o.conservesMatter ? "" : "; this preset does not conserve matter by design (corrosion)");
  const std::vector<std::string> written = writeErosion(o, outDir, o.preset.empty() ? "eroded" : o.preset);
  for (const std::string& p : written) std::printf("  wrote %s\n", p.c_str());
  return 0;
}

// Checks every section of a scene file without running anything.
int runValidate(const std::string& path) {
  const std::string text = readTextFile(path);
  const nlohmann::json doc = Atoll::io::json_fields::parseJsonText(text);
  Atoll::io::json_fields::checkEnvelope(doc, {"island", "erosion"}, Atoll::io::kSceneVersion);
  if (!doc.contains("island") && !doc.contains("erosion"))
    throw Atoll::InputError("scene", "has no section to check (island or erosion)");
  if (doc.contains("island")) {
    nlohmann::json islandOnly = doc;
    islandOnly.erase("erosion");
    const Atoll::io::Scene s = Atoll::io::parseScene(islandOnly.dump());
    const auto grid = Atoll::island::islandGrid(s.island);
    std::printf("%s: valid island (grid %dx%d, cell %.3g m)\n", path.c_str(), grid.nx, grid.ny, grid.cellSize.x);
  }
  if (doc.contains("erosion")) {
    const Atoll::erosion::ErosionOutcome o = Atoll::erosion::checkErosionScene(text);
    std::printf("%s: valid erosion section (preset '%s' on a %s terrain)\n", path.c_str(), o.preset.c_str(),
                o.representation.c_str());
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
      ->check(CLI::Validator([](const std::string& v) { return v.empty() ? std::string("a preset name is needed") : std::string(); },
                             "NAME"));
  erode->add_option("-o,--out", erodeOut, "Output folder")->capture_default_str();
  erode->add_option("--particles", erodeParticles, "Particles per iteration (overrides the preset; 0: the terrain as built)")
      ->check(CLI::Range(0, Atoll::limits::kMaxParticlesPerIteration));
  erode->add_option("--iterations", erodeIterations, "Iterations (overrides the preset; 0: the terrain as built)")->check(CLI::Range(0, Atoll::limits::kMaxIterations));
  auto* presets = app.add_subcommand("presets", "List the erosion presets");

  CLI11_PARSE(app, argc, argv);
  // A full disk or a file-size limit makes writes fail (and the run clean up) instead of
  // killing the process half-way through a file.
  std::signal(SIGXFSZ, SIG_IGN);
  std::optional<tbb::global_control> threadLimit;
  if (threads > 0) threadLimit.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  try {
    if (*island) return runIsland(scenePath, outDir, resolution, stem);
    if (*erode) return runErode(erodeScene, erodePreset, erodeOut, erodeParticles, erodeIterations);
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
