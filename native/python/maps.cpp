// Bindings of the terrain maps (io/TerrainMaps.h): numpy grids in, the written files' paths out.
#include <pybind11/stl.h>

#include <map>
#include <optional>

#include "atoll/io/TerrainMaps.h"
#include "convert.h"

namespace Atoll::python {
namespace {

template <class T>
using Array = py::array_t<T, py::array::c_style | py::array::forcecast>;

py::dict writeTerrainMaps(const std::string& folder, const std::string& stem, const Array<float>& height,
                          std::pair<double, double> origin, std::pair<double, double> cell,
                          const std::optional<Array<std::uint8_t>>& regions, const std::optional<Array<float>>& erosion,
                          const std::optional<Array<float>>& deposition) {
  const Grid<float> h = fromNumpy<float>(height, "height", origin, cell);
  std::optional<Grid<std::uint8_t>> r;
  std::optional<Grid<float>> e, d;
  if (regions) r = fromNumpy<std::uint8_t>(*regions, "regions", origin, cell);
  if (erosion) e = fromNumpy<float>(*erosion, "erosion", origin, cell);
  if (deposition) d = fromNumpy<float>(*deposition, "deposition", origin, cell);
  std::map<std::string, std::string> paths;
  {
    py::gil_scoped_release release;
    paths = io::writeTerrainMaps({&h, r ? &*r : nullptr, e ? &*e : nullptr, d ? &*d : nullptr}, folder, stem);
  }
  py::dict out;
  for (const auto& [name, path] : paths) out[py::str(name)] = path;
  return out;
}

}  // namespace

void bindMaps(py::module_& m) {
  m.def("write_terrain_maps", &writeTerrainMaps, py::arg("folder"), py::arg("stem"), py::arg("height"), py::arg("origin"),
        py::arg("cell_size"), py::arg("regions") = py::none(), py::arg("erosion") = py::none(),
        py::arg("deposition") = py::none(),
        "Writes <folder>/<stem>.height.exr/.height.png, mask_<region>.png, erosion/sediment/change.png, flow.png, "
        ".layers.exr and .maps.json from (ny, nx) grids [m], all or none (docs/maps.md); returns their paths by map name");
  m.def(
      "flow_accumulation",
      [](const Array<float>& height, std::pair<double, double> cell) {
        const Grid<float> h = fromNumpy<float>(height, "height", {0.0, 0.0}, cell);
        Grid<float> acc;
        {
          py::gil_scoped_release release;
          acc = io::flowAccumulation(h);
        }
        return toNumpy(std::move(acc));
      },
      py::arg("height"), py::arg("cell_size") = std::make_pair(1.0, 1.0),
      "D8 flow accumulation of a (ny, nx) height grid [m]: the samples draining through each sample, itself included");
}

}  // namespace Atoll::python
