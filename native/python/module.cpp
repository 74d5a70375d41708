// _atoll: the thin pybind11 layer over the Atoll engine. Python's `atoll` package wraps it.
#include <pybind11/pybind11.h>

#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"
#include "atoll/core/Progress.h"

namespace py = pybind11;

namespace Atoll::python {
void bindScene(py::module_& m);
void bindIslandResult(py::module_& m);
void bindIsland(py::module_& m);
void bindTerrain(py::module_& m);
void bindErosionResult(py::module_& m);
void bindErosion(py::module_& m);
void bindEcosystem(py::module_& m);
void bindMaps(py::module_& m);
}  // namespace Atoll::python

PYBIND11_MODULE(_atoll, m) {
  m.doc() = "Atoll native engine (use the `atoll` package)";
  // A bad input is a ValueError whose `path` is the JSON path of the bad value and `detail` what
  // is wrong with it: callers attribute errors without reading the message.
  static py::exception<Atoll::InputError> inputError(m, "InputError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Atoll::InputError& e) {
      py::object error = py::reinterpret_borrow<py::object>(inputError.ptr())(e.what());
      error.attr("path") = e.field();
      error.attr("detail") = e.detail();
      PyErr_SetObject(inputError.ptr(), error.ptr());
    }
  });
  py::register_exception<Atoll::IoError>(m, "IoError", PyExc_OSError);
  py::register_exception<Atoll::Cancelled>(m, "Cancelled", PyExc_RuntimeError);

  py::class_<Atoll::JobControl>(m, "Job", "Progress and cancellation of a long job")
      .def(py::init<>())
      .def("cancel", &Atoll::JobControl::cancel)
      .def_property_readonly("cancelled", &Atoll::JobControl::cancelled)
      .def_property_readonly("progress", &Atoll::JobControl::progress);

  namespace limits = Atoll::limits;
  py::dict limitsDict;
  limitsDict["world_extent"] = limits::kWorldExtent;
  limitsDict["max_length"] = limits::kMaxLength;
  limitsDict["grid_side"] = limits::kMaxGridSide;
  limitsDict["grid_samples"] = static_cast<long long>(limits::kMaxGridSamples);
  limitsDict["stroke_points"] = limits::kMaxStrokePoints;
  limitsDict["curve_samples"] = static_cast<long long>(limits::kMaxCurveSamples);
  limitsDict["json_depth"] = limits::kMaxJsonDepth;
  limitsDict["document_bytes"] = limits::kMaxDocumentBytes;
  limitsDict["particles_per_iteration"] = limits::kMaxParticlesPerIteration;
  limitsDict["iterations"] = limits::kMaxIterations;
  limitsDict["particles"] = static_cast<long long>(limits::kMaxParticles);
  limitsDict["particle_steps"] = limits::kMaxParticleSteps;
  limitsDict["voxels"] = static_cast<long long>(limits::kMaxVoxels);
  limitsDict["fluid_cells_per_side"] = limits::kMaxFluidCellsPerSide;
  limitsDict["fluid_cells"] = static_cast<long long>(limits::kMaxFluidCells);
  limitsDict["fluid_steps"] = limits::kMaxFluidSteps;
  limitsDict["mesh_triangles"] = static_cast<long long>(limits::kMaxMeshTriangles);
  m.attr("LIMITS") = limitsDict;

  Atoll::python::bindScene(m);
  Atoll::python::bindIslandResult(m);
  Atoll::python::bindIsland(m);
  Atoll::python::bindTerrain(m);
  Atoll::python::bindErosionResult(m);
  Atoll::python::bindErosion(m);
  Atoll::python::bindEcosystem(m);
  Atoll::python::bindMaps(m);
}
