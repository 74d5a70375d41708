// Bindings of scene documents: the envelope and its sections, read and checked as the CLI does.
#include <pybind11/stl.h>

#include "atoll/io/SceneFile.h"
#include "atoll/io/scene/Document.h"
#include "atoll/pipeline/SceneRun.h"
#include "convert.h"

namespace Atoll::python {

void bindScene(py::module_& m) {
  m.attr("SCENE_VERSION") = io::kSceneVersion;
  py::list sections;
  for (const io::SectionKind& k : io::sceneSections()) sections.append(std::string(k.name));
  m.attr("SCENE_SECTIONS") = py::tuple(sections);
  m.def(
      "default_scene_json", [] { return io::sceneToJson(io::defaultScene()); }, "The built-in default scene as JSON text");
  m.def(
      "normalize_scene_json", [](const std::string& s) { return io::normalizedDocument(io::parseDocument(s)); },
      py::arg("scene_json"),
      "Parses and migrates a scene document; returns it with every field of its island section written and its other sections as "
      "given");
  m.def(
      "check_scene",
      [](const std::string& s) {
        const io::SceneDocument doc = io::parseDocument(s);
        py::gil_scoped_release release;
        return pipeline::checkScene(doc);
      },
      py::arg("scene_json"),
      "Checks every section of a scene without running it (as `atoll validate`); returns one line per section");
}

}  // namespace Atoll::python
