// Bindings of the island engine.
#include <pybind11/stl.h>

#include "atoll/io/SceneFile.h"
#include "atoll/island/IslandGenerator.h"
#include "atoll/island/Region.h"
#include "convert.h"

namespace Atoll::python {

namespace {

island::IslandFields generate(const std::string& sceneJson, JobControl* job) {
  io::Scene scene = io::parseScene(sceneJson);
  py::gil_scoped_release release;
  return island::generateIsland(scene.island, job);
}

}  // namespace

void bindIsland(py::module_& m) {
  py::list regions, rings, bands, colours;
  for (auto n : island::kRegionNames) regions.append(std::string(n));
  for (auto n : island::kRingNames) rings.append(std::string(n));
  for (auto n : island::kResistanceBands) bands.append(std::string(n));
  for (const auto& c : island::kRegionColours) colours.append(py::make_tuple(c[0], c[1], c[2]));
  m.attr("REGIONS") = py::tuple(regions);
  m.attr("RING_REGIONS") = py::tuple(rings);
  m.attr("RESISTANCE_BANDS") = py::tuple(bands);
  m.attr("REGION_COLOURS") = py::tuple(colours);
  m.def(
      "island_grid",
      [](const std::string& s) {
        const GridGeometry g = island::islandGrid(io::parseScene(s).island);
        return py::make_tuple(g.nx, g.ny, py::make_tuple(g.origin.x, g.origin.y), py::make_tuple(g.cellSize.x, g.cellSize.y));
      },
      py::arg("scene_json"), "Validates the island of a scene; returns (nx, ny, origin, cell_size)");
  m.def("generate_island", &generate, py::arg("scene_json"), py::arg("job") = nullptr,
        "Generates the island of a scene; returns an Island");
}

}  // namespace Atoll::python
