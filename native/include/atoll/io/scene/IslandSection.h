#pragma once
/// @file IslandSection.h
/// @brief The reader and writer of a scene's "island" section (docs/scene-file.md): JSON in, the
/// island engine's plain spec (IslandSketch) out, and back. Sees only its section.
#include "atoll/io/JsonFields.h"
#include "atoll/island/IslandSketch.h"

namespace Atoll::io {

/// @brief Reads the "island" section. Throws InputError naming the JSON path of the first bad
/// value (e.g. "island.rings[2].points[7]"), unknown keys included.
island::IslandSketch readIslandSection(const json_fields::json& section);
/// @brief The "island" section of a sketch: every field written, stable key order.
json_fields::json islandSectionJson(const island::IslandSketch& sketch);

}  // namespace Atoll::io
