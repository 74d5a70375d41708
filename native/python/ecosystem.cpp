// Bindings of the ecosystem (thesis ch. 3): scene in, the environment's grids (numpy views that
// keep the result alive), the environmental objects and the iterations' reports out, written by
// the same io::writeEcosystemFiles as the CLI's.
#include <pybind11/stl.h>
#include <tbb/task_arena.h>

#include <optional>

#include "atoll/ecosystem/Definitions.h"
#include "atoll/io/EcosystemFiles.h"
#include "atoll/io/Presets.h"
#include "atoll/pipeline/EcosystemRun.h"
#include "convert.h"

namespace Atoll::python {
namespace {

using io::EcosystemOutcome;
using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

EcosystemOutcome runEcosystem(const std::string& sceneJson, const std::optional<FloatArray>& height,
                              std::pair<double, double> origin, std::pair<double, double> cell, JobControl* job, int threads,
                              const std::optional<DoubleArray>& mask) {
  std::optional<Grid<float>> given;
  if (height) given = fromNumpy<float>(*height, "height", origin, cell);
  std::optional<Grid<double>> fitnessMask;
  if (mask) fitnessMask = fromNumpy<double>(*mask, "mask", origin, cell);
  if (threads < 0 || threads > 1024) throw InputError("threads", "must be 0 (all cores) or a thread count");
  EcosystemOutcome o;
  {
    py::gil_scoped_release release;
    tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
    arena.execute([&] {
      o = pipeline::runEcosystemScene(sceneJson, given ? &*given : nullptr, job, fitnessMask ? &*fitnessMask : nullptr);
    });
  }
  return o;
}

const char* kindName(ecosystem::SkeletonKind k) { return ecosystem::skeletonName(k); }

py::list objectsList(const EcosystemOutcome& o) {
  py::list out;
  for (const ecosystem::EnvironmentalObject& obj : o.objects) {
    py::dict d;
    d["id"] = obj.id;
    d["type"] = o.definitions.types[static_cast<std::size_t>(obj.type)].name;
    d["skeleton"] = kindName(obj.skeleton.kind);
    py::array_t<double> points({static_cast<py::ssize_t>(obj.skeleton.points.size()), py::ssize_t{2}});
    auto w = points.mutable_unchecked<2>();
    for (std::size_t k = 0; k < obj.skeleton.points.size(); ++k) {
      w(static_cast<py::ssize_t>(k), 0) = obj.skeleton.points[k].x;
      w(static_cast<py::ssize_t>(k), 1) = obj.skeleton.points[k].y;
    }
    d["points"] = points;
    d["age"] = obj.age;
    d["fitness"] = obj.fitness;
    d["iterations"] = obj.iterations;
    d["forced"] = obj.forced;
    out.append(d);
  }
  return out;
}

py::list erosionPassesList(const py::object& self) {
  const EcosystemOutcome& o = self.cast<const EcosystemOutcome&>();
  py::list out;
  for (const io::ErosionPassOutcome& e : o.erosionPasses) {
    py::dict d;
    d["after_iteration"] = e.afterIteration;
    d["detached"] = e.report.detached;
    d["deposited"] = e.report.deposited;
    for (auto [name, g] :
         {std::pair{"hardness", &e.hardness}, std::pair{"erosion", &e.erosion}, std::pair{"deposition", &e.deposition}})
      d[name] = view(g->data(), {g->ny(), g->nx()}, self);
    out.append(d);
  }
  return out;
}

py::list reportsList(const EcosystemOutcome& o) {
  py::list out;
  for (const ecosystem::IterationReport& r : o.reports) {
    py::dict d;
    d["spawned"] = r.spawned;
    d["died"] = r.died;
    d["alive"] = r.alive;
    py::list steps;
    for (const ecosystem::TransportReport& t : r.materials) steps.append(py::make_tuple(t.steps, t.steady));
    d["material_steps"] = steps;  // (Euler steps, steady) per material
    out.append(d);
  }
  return out;
}

}  // namespace

void bindEcosystem(py::module_& m) {
  m.def("default_ecosystem_definitions", &io::defaultEcosystemDefinitions,
        "The built-in ecosystem definitions (materials and object types of thesis ch. 3) as JSON text");
  py::class_<EcosystemOutcome>(m, "EcosystemResult",
                               "What a scene's ecosystem section produced: the environment after its last iteration, "
                               "the environmental objects alive then, one report per iteration")
      .def_property_readonly(
          "height",
          [](const py::object& self) {
            const Grid<float>& h = self.cast<const EcosystemOutcome&>().environment.heights;
            return view(h.data(), {h.ny(), h.nx()}, self);
          },
          "(ny, nx) float32: the terrain H with the objects' height modifiers [m]")
      .def_property_readonly(
          "base_height",
          [](const py::object& self) {
            const Grid<float>& h = self.cast<const EcosystemOutcome&>().environment.baseHeights;
            return view(h.data(), {h.ny(), h.nx()}, self);
          },
          "(ny, nx) float32: the terrain the objects grew on, with the events' subsidence and uplift [m]")
      .def_property_readonly(
          "materials",
          [](const py::object& self) {
            const EcosystemOutcome& o = self.cast<const EcosystemOutcome&>();
            py::dict d;
            for (std::size_t m = 0; m < o.environment.materials.size(); ++m) {
              const Grid<double>& g = o.environment.materials[m];
              d[py::str(o.definitions.materials[m].name)] = view(g.data(), {g.ny(), g.nx()}, self);
            }
            return d;
          },
          "{material: (ny, nx) float64}: each environmental material [amount/m^2]")
      .def_property_readonly(
          "currents",
          [](const py::object& self) {
            const Grid<Vec2>& w = self.cast<const EcosystemOutcome&>().environment.currents;
            static_assert(sizeof(Vec2) == 2 * sizeof(double));
            return view(reinterpret_cast<const double*>(w.data()), {w.ny(), w.nx(), py::ssize_t{2}}, self);
          },
          "(ny, nx, 2) float64: the currents W = W_user + W_simulation + W_objects [m/s]")
      .def_property_readonly(
          "origin",
          [](const EcosystemOutcome& o) {
            const GridGeometry& g = o.environment.heights.geometry();
            return std::make_pair(g.origin.x, g.origin.y);
          },
          "World position of sample [0, 0] [m]")
      .def_property_readonly(
          "cell_size",
          [](const EcosystemOutcome& o) {
            const GridGeometry& g = o.environment.heights.geometry();
            return std::make_pair(g.cellSize.x, g.cellSize.y);
          },
          "Spacing of the samples [m]")
      .def_property_readonly(
          "water_level", [](const EcosystemOutcome& o) { return o.environment.waterLevel; }, "L [m]")
      .def_property_readonly(
          "time", [](const EcosystemOutcome& o) { return o.environment.time; }, "Simulated time [s]")
      .def_property_readonly(
          "temperature", [](const EcosystemOutcome& o) { return o.environment.temperature; }, "Surface temperature [°C]")
      .def_property_readonly("objects", &objectsList,
                             "The objects alive: [{id, type, skeleton ('point'|'curve'|'region'), points (n, 2) [m], "
                             "age [s], fitness, iterations, forced}]")
      .def_property_readonly("reports", &reportsList, "One per iteration: {spawned, died, alive, material_steps}")
      .def_property_readonly("erosion_passes", &erosionPassesList,
                             "The erosion passes between the rounds of a coupled scene: [{after_iteration, detached [m^3], "
                             "deposited [m^3], hardness, erosion, deposition (ny, nx) float32 (hardness empty when not "
                             "coupled) [m]}]")
      .def_property_readonly(
          "type_colors",
          [](const EcosystemOutcome& o) {
            py::dict d;
            for (const auto& t : o.definitions.types) d[py::str(t.name)] = py::make_tuple(t.color[0], t.color[1], t.color[2]);
            return d;
          },
          "{type: (r, g, b)}: each object type's display colour, linear RGB in [0, 1]")
      .def_property_readonly(
          "section_json", [](const EcosystemOutcome& o) { return o.sceneJson; }, "The section as it ran, JSON text")
      .def(
          "objects_json", [](const EcosystemOutcome& o) { return io::ecosystemObjectsJson(o); },
          "The objects and the iterations as the CLI's <stem>.objects.json writes them")
      .def(
          "preview",
          [](const EcosystemOutcome& o) {
            std::vector<std::uint8_t> rgb = io::ecosystemPreview(o);
            const Grid<float>& h = o.environment.heights;
            py::array_t<std::uint8_t> a({h.ny(), h.nx(), 3});
            std::copy(rgb.begin(), rgb.end(), a.mutable_data());
            return a;
          },
          "(ny, nx, 3) uint8: the top view the CLI writes as <stem>.ecosystem.png (row 0 = north)");
  m.def("run_ecosystem", &runEcosystem, py::arg("scene_json"), py::arg("height") = py::none(),
        py::arg("origin") = std::make_pair(0.0, 0.0), py::arg("cell_size") = std::make_pair(1.0, 1.0), py::arg("job") = nullptr,
        py::arg("threads") = 0, py::arg("mask") = py::none(), "Runs a scene's ecosystem section; returns an EcosystemResult");
  m.def(
      "write_ecosystem_files",
      [](const EcosystemOutcome& o, const std::string& dir, const std::string& stem) {
        py::gil_scoped_release release;
        return io::writeEcosystemFiles(o, dir, stem);
      },
      py::arg("result"), py::arg("folder"), py::arg("stem") = "scene",
      "Writes an EcosystemResult as the CLI does (all files or none); returns the paths");
}

}  // namespace Atoll::python
