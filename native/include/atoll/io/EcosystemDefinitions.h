#pragma once
/// @file EcosystemDefinitions.h
/// @brief The reader and writer of an ecosystem definitions file (docs/ecosystem-definitions.md,
/// docs/ecosystem-definitions.schema.json): JSON in, the ecosystem engine's plain definitions
/// (ecosystem/Definitions.h) out, and back. The expressions are read as text: compile them with
/// ecosystem::compileDefinitions().
#include <string>

#include "atoll/ecosystem/Definitions.h"
#include "atoll/io/JsonFields.h"

namespace Atoll::io {

/// @brief The "schema" a definitions file declares.
inline constexpr const char* kDefinitionsSchema = "atoll.ecosystem-definitions";
/// @brief The version of the definitions format this Atoll reads and writes.
inline constexpr int kDefinitionsVersion = 1;

/// @brief Reads a parsed definitions document. Materials and types come in the order of their
/// names (JSON objects are unordered). Throws InputError naming the JSON path of the first bad
/// value ("materials.sand.decay", "types.reef.deposition.sand"), unknown keys (with the known
/// ones) and a wrong schema or version included; then validates (ecosystem::validateDefinitions).
ecosystem::Definitions readDefinitionsJson(const json_fields::json& document);
/// @brief Parses and reads definitions JSON text; InputError("definitions", ...) if it is not JSON.
ecosystem::Definitions readDefinitions(const std::string& jsonText);
/// @brief Reads a definitions file; IoError if it cannot be read.
ecosystem::Definitions readDefinitionsFile(const std::string& path);

/// @brief The document of a set of definitions: every field written, stable key order.
json_fields::json definitionsJson(const ecosystem::Definitions& definitions);
/// @brief The same as JSON text.
std::string definitionsToJson(const ecosystem::Definitions& definitions, int indent = 2);

}  // namespace Atoll::io
