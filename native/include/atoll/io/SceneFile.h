#pragma once
/// @file SceneFile.h
/// @brief Island scenes: a document (io/scene/Document.h) with an "island" section, read and written.
#include <cstdint>
#include <string>

#include "atoll/io/scene/Document.h"
#include "atoll/island/IslandSketch.h"

namespace Atoll::io {

/// @brief A parsed scene file.
struct Scene {
  island::IslandSketch island;  ///< the island sketch and parameters
  std::uint64_t seed = 0;       ///< seed of every stochastic process of the scene
};

/// @brief The island scene of a parsed document (its "island" section and seed).
Scene sceneOf(const SceneDocument& document);
/// @brief Parses scene JSON text. Throws InputError naming the JSON path of the first bad
/// value (e.g. "island.rings[2].points[7]"), unknown keys included.
Scene parseScene(const std::string& json);
/// @brief Reads and parses a scene file; IoError if it cannot be read.
Scene loadScene(const std::string& path);
/// @brief Serialises a scene to JSON text (every field written; stable key order).
std::string sceneToJson(const Scene& scene, int indent = 2);
/// @brief A document as JSON text with every field of its island section written (the section
/// read and written back) and every other section as given; the current version.
std::string normalizedDocument(const SceneDocument& document, int indent = 2);
/// @brief The built-in default scene: a hand-drawn-looking atoll with a barrier reef,
/// one wind stroke and a volcanic profile.
Scene defaultScene();

}  // namespace Atoll::io
