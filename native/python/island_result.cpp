// The generated island, bound once: the engine's IslandFields itself, its grids seen from numpy
// without copies (views that keep the island alive), written by io::writeIslandFiles (the CLI's
// writer), picklable, and constructible from its fields (arrays read back from a file).
#include <pybind11/stl.h>

#include <cstring>
#include <string>

#include "atoll/io/IslandFiles.h"
#include "atoll/island/IslandGenerator.h"
#include "convert.h"

namespace Atoll::python {
namespace {

using island::IslandFields;

template <class T>
using Array = py::array_t<T, py::array::c_style | py::array::forcecast>;

template <class T>
py::array_t<T> gridView(py::object self, Grid<T> IslandFields::*member) {
  const Grid<T>& g = self.cast<const IslandFields&>().*member;
  return view(g.data(), {g.ny(), g.nx()}, self);
}

// The island's fields from arrays and placement; the grids must share the height's shape.
IslandFields islandFromFields(const Array<float>& height, const Array<std::uint8_t>& regions, const Array<float>& coral,
                              const Array<float>& xtilde, std::pair<double, double> origin, std::pair<double, double> cell,
                              double waterLevel, std::pair<double, double> center) {
  IslandFields f;
  f.height = fromNumpy<float>(height, "height", origin, cell);
  f.regions = fromNumpy<std::uint8_t>(regions, "regions", origin, cell);
  f.coral = fromNumpy<float>(coral, "coral", origin, cell);
  f.xtilde = fromNumpy<float>(xtilde, "xtilde", origin, cell);
  for (const auto* other : {&f.regions.geometry(), &f.coral.geometry(), &f.xtilde.geometry()})
    if (other->nx != f.height.nx() || other->ny != f.height.ny())
      throw InputError("regions/coral/xtilde", "must have the same shape as height");
  if (!std::isfinite(waterLevel)) throw InputError("water_level", "must be finite");
  f.waterLevel = waterLevel;
  f.center = {center.first, center.second};
  return f;
}

py::tuple islandState(const IslandFields& f) {
  return py::make_tuple(f.waterLevel, f.center.x, f.center.y, gridState<float>(f.height), gridState<std::uint8_t>(f.regions),
                        gridState<float>(f.coral), gridState<float>(f.xtilde));
}

IslandFields islandFromState(const py::tuple& t) {
  if (t.size() != 7) throw InputError("state", "is not the state of an Island");
  IslandFields f;
  f.waterLevel = t[0].cast<double>();
  f.center = {t[1].cast<double>(), t[2].cast<double>()};
  auto grid = [](const py::handle& s, auto&& read) {
    auto g = read(py::reinterpret_borrow<py::object>(s));
    if (!g) throw InputError("state", "an Island has every grid");
    return std::move(*g);
  };
  f.height = grid(t[3], [](const py::object& s) { return gridFromState<float>(s); });
  f.regions = grid(t[4], [](const py::object& s) { return gridFromState<std::uint8_t>(s); });
  f.coral = grid(t[5], [](const py::object& s) { return gridFromState<float>(s); });
  f.xtilde = grid(t[6], [](const py::object& s) { return gridFromState<float>(s); });
  return f;
}

}  // namespace

void bindIslandResult(py::module_& m) {
  using F = IslandFields;
  py::class_<F>(m, "Island",
                "A generated island. Arrays are (ny, nx): row j is the world-Y index, column i the world-X index; they are "
                "views of the island (no copies).")
      .def(py::init(&islandFromFields), py::arg("height"), py::arg("regions"), py::arg("coral"), py::arg("xtilde"),
           py::arg("origin"), py::arg("cell_size"), py::arg("water_level"), py::arg("center"),
           "An island from its fields (arrays read back from a file)")
      .def_property_readonly(
          "height", [](py::object self) { return gridView(self, &F::height); }, "float32, terrain height [m]")
      .def_property_readonly(
          "regions", [](py::object self) { return gridView(self, &F::regions); }, "uint8, region id (atoll.REGIONS)")
      .def_property_readonly(
          "coral", [](py::object self) { return gridView(self, &F::coral); },
          "float32, coral thickness above the subsided terrain [m]")
      .def_property_readonly(
          "xtilde", [](py::object self) { return gridView(self, &F::xtilde); },
          "float32, piecewise parametric distance x~ (eq. 2.1)")
      .def_property_readonly(
          "origin",
          [](const F& f) {
            return std::pair{f.height.geometry().origin.x, f.height.geometry().origin.y};
          },
          "World (x, y) of sample [0, 0] [m]")
      .def_property_readonly(
          "cell_size",
          [](const F& f) {
            return std::pair{f.height.geometry().cellSize.x, f.height.geometry().cellSize.y};
          },
          "Sample spacing (dx, dy) [m]")
      .def_readonly("water_level", &F::waterLevel, "L [m]")
      .def_property_readonly(
          "center",
          [](const F& f) {
            return std::pair{f.center.x, f.center.y};
          },
          "Island centre (x, y) [m]")
      .def_property_readonly(
          "shape",
          [](const F& f) {
            return std::pair{f.height.ny(), f.height.nx()};
          },
          "(ny, nx)")
      .def(
          "positions",
          [](const F& f) {
            const GridGeometry g = f.height.geometry();
            py::array_t<double> xs({g.ny, g.nx}), ys({g.ny, g.nx});
            double* x = xs.mutable_data();
            double* y = ys.mutable_data();
            for (int j = 0; j < g.ny; ++j)
              for (int i = 0; i < g.nx; ++i) {
                *x++ = g.origin.x + g.cellSize.x * i;
                *y++ = g.origin.y + g.cellSize.y * j;
              }
            return std::pair{xs, ys};
          },
          "World (x, y) of every sample as two (ny, nx) arrays [m]")
      .def(py::pickle([](const F& f) { return islandState(f); }, [](const py::tuple& t) { return islandFromState(t); }))
      .def("__repr__", [](const F& f) {
        return "<atoll.Island " + std::to_string(f.height.nx()) + "x" + std::to_string(f.height.ny()) + ">";
      });

  m.def(
      "write_island_files",
      [](const F& f, const std::string& dir, const std::string& stem) {
        io::IslandFilePaths p;
        {
          py::gil_scoped_release release;
          p = io::writeIslandFiles(f, dir, stem);
        }
        py::dict d;
        d["exr"] = p.exr;
        d["png"] = p.png;
        d["ply"] = p.ply;
        return d;
      },
      py::arg("island"), py::arg("folder"), py::arg("stem"),
      "Writes <folder>/<stem>.exr/.png/.ply (the CLI's writer); returns their paths");
}

}  // namespace Atoll::python
