#include "atoll/io/IslandFiles.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "atoll/core/Error.h"
#include "atoll/io/Exr.h"
#include "atoll/io/Ply.h"
#include "atoll/io/Png.h"
#include "atoll/io/StagedFiles.h"
#include "atoll/island/Region.h"
#include "atoll/mesh/HeightFieldMesh.h"

namespace Atoll::io {

IslandFilePaths writeIslandFiles(const island::IslandFields& f, const std::string& dir, const std::string& stem,
                                 const std::string* sceneJson) {
  if (stem.empty() || stem.find('/') != std::string::npos)
    throw InputError("stem", "must be a plain file name, got '" + stem + "'");
  StagedFiles staged(dir);
  IslandFilePaths paths{staged.target(stem + ".exr"), staged.target(stem + ".png"), staged.target(stem + ".ply"), {}};
  const std::string exr = staged.stage(stem + ".exr"), png = staged.stage(stem + ".png"), ply = staged.stage(stem + ".ply");
  if (sceneJson) {
    paths.scene = staged.target(stem + ".scene.json");
    writeTextFile(staged.stage(stem + ".scene.json"), *sceneJson + "\n");
  }

  Grid<std::uint32_t> regions(f.regions.geometry());
  for (std::size_t k = 0; k < regions.size(); ++k) regions.data()[k] = f.regions.data()[k];
  writeExr(exr, {{"height", &f.height, nullptr},
                 {"coral", &f.coral, nullptr},
                 {"xtilde", &f.xtilde, nullptr},
                 {"region", nullptr, &regions}});

  std::vector<std::array<std::uint8_t, 3>> colours;
  for (const auto& c : island::kRegionColours) {
    auto srgb = [](float v) {
      return static_cast<std::uint8_t>(std::clamp(std::pow(v, 1.0f / 2.2f), 0.0f, 1.0f) * 255.0f + 0.5f);
    };
    colours.push_back({srgb(c[0]), srgb(c[1]), srgb(c[2])});
  }
  writePng(png, f.height.nx(), f.height.ny(), shadedRelief(f.height, f.regions, colours, f.waterLevel));

  const TriangleMesh tri = heightFieldMesh(f.height);
  PlyMesh plyMesh;
  plyMesh.positions = tri.positions;
  plyMesh.faceIndices = mesh::heightFieldQuads(f.height.nx(), f.height.ny());
  plyMesh.verticesPerFace = 4;
  plyMesh.floatProperties = {{"height", {f.height.values().begin(), f.height.values().end()}},
                             {"coral", {f.coral.values().begin(), f.coral.values().end()}},
                             {"xtilde", {f.xtilde.values().begin(), f.xtilde.values().end()}}};
  plyMesh.ucharProperties = {{"region", f.regions.values()}};
  writePly(ply, plyMesh);
  staged.commit();
  return paths;
}

}  // namespace Atoll::io
