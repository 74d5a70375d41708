#pragma once
/// @file Document.h
/// @brief The scene document (docs/scene-file.md): an envelope (schema, version, seed) around
/// one section per engine. Every entry point (CLI, Python, add-on, worker) reads a scene through
/// parseDocument: unknown sections and keys and unsupported versions are refused there, older
/// versions migrated, and each engine's reader (io/scene/*Section.h) sees only its section.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "atoll/io/JsonFields.h"

namespace Atoll::io {

using json_fields::json;

/// @brief The scene-file version this Atoll writes; it reads 1 .. kSceneVersion.
/// 1: the first. 2: the document's seed is the seed of every section that gives none of its own
/// (version 1 ignored it in the erosion section; migrateScene keeps such files' results).
inline constexpr int kSceneVersion = 2;

/// @brief A kind of section a scene may hold.
struct SectionKind {
  std::string_view name;    ///< its key in the document
  std::string_view engine;  ///< the engine that reads it (thesis chapter)
};

/// @brief Every section a scene may hold, in the order `atoll run` runs them (a section may use
/// the results of those before it: erosion erodes the island's heights).
const std::vector<SectionKind>& sceneSections();

/// @brief A parsed, migrated and checked scene document.
struct SceneDocument {
  int fileVersion = kSceneVersion;    ///< the version the file was written in (current if it gives none)
  std::optional<std::uint64_t> seed;  ///< the document's seed, if it gives one
  json sections = json::object();     ///< each section present, by name, as written (migrated)

  bool has(std::string_view name) const { return sections.contains(std::string(name)); }
  /// @brief The section `name`; InputError(name, "is missing") if the document has none.
  const json& section(std::string_view name) const;
  /// @brief The names of the sections present, in sceneSections() order.
  std::vector<std::string> present() const;
};

/// @brief Parses scene JSON text (json_fields::parseJsonText's limits), checks its envelope
/// against the section registry and migrates an older version. Throws InputError naming the
/// JSON path: "eroison: unknown section or key (known: …)", "version: scene version 99 is not
/// supported (this Atoll reads 1 to 2)".
SceneDocument parseDocument(const std::string& text);
/// @brief As parseDocument, on JSON already parsed.
SceneDocument readDocument(const json& document);

/// @brief Rewrites a document of version `from` (1 .. kSceneVersion) as a current one with the
/// same meaning; the envelope is assumed checked. Each step is one function (Document.cpp).
json migrateScene(json document, int from);

}  // namespace Atoll::io
