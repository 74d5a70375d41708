#include "atoll/io/scene/Document.h"

#include <algorithm>
#include <iterator>

#include "atoll/core/Error.h"
#include "atoll/erosion/ErosionParams.h"
#include "atoll/io/Presets.h"

namespace Atoll::io {
namespace {

using namespace json_fields;

constexpr const char* kEnvelopeKeys[] = {"schema", "version", "seed"};

std::string knownKeys() {
  std::string list;
  for (const char* k : kEnvelopeKeys) list += std::string(list.empty() ? "" : ", ") + k;
  for (const SectionKind& s : sceneSections()) list += ", " + std::string(s.name);
  return list;
}

bool isSection(const std::string& key) {
  for (const SectionKind& s : sceneSections())
    if (s.name == key) return true;
  return false;
}

// Version 1 -> 2. Version 1 ran the erosion section with its preset's seed whatever the
// document's; version 2 takes the document's seed where the section gives none. A version 1
// file that has both a document seed and an erosion section without one is pinned to the
// preset's seed, so it gives the results it always gave.
json migrate1to2(json doc) {
  if (!doc.contains("seed") || !doc.contains("erosion") || !doc["erosion"].is_object()) return doc;
  json& erosion = doc["erosion"];
  if (erosion.contains("seed") && !erosion["seed"].is_null()) return doc;
  const json& preset = erosion.contains("preset") ? erosion["preset"] : json("rain");
  if (!preset.is_string()) return doc;  // the erosion reader names the bad preset
  const auto names = erosionPresetNames();
  if (std::find(names.begin(), names.end(), preset.get<std::string>()) == names.end()) return doc;
  const json p = json::parse(erosionPresetJson(preset.get<std::string>()));
  if (p.contains("erosion") && p["erosion"].contains("seed"))
    erosion["seed"] = p["erosion"]["seed"];
  else
    erosion["seed"] = erosion::ErosionParams{}.seed;
  return doc;
}

using Migration = json (*)(json);
// kMigrations[v - 1] turns version v into v + 1.
constexpr Migration kMigrations[] = {migrate1to2};
static_assert(std::size(kMigrations) == kSceneVersion - 1, "one migration per version step");

}  // namespace

const std::vector<SectionKind>& sceneSections() {
  static const std::vector<SectionKind> kinds{
      {"island", "coral reef islands (thesis ch. 2)"},
      {"erosion", "particle erosion (thesis ch. 5)"},
      {"ecosystem", "semantic ecosystems of environmental objects (thesis ch. 3)"},
  };
  return kinds;
}

const json& SceneDocument::section(std::string_view name) const {
  auto it = sections.find(std::string(name));
  if (it == sections.end())
    throw InputError(std::string(name), "is missing: the scene has no \"" + std::string(name) + "\" section");
  return *it;
}

std::vector<std::string> SceneDocument::present() const {
  std::vector<std::string> names;
  for (const SectionKind& s : sceneSections())
    if (has(s.name)) names.emplace_back(s.name);
  return names;
}

json migrateScene(json document, int from) {
  if (from < 1 || from > kSceneVersion) throw InputError("version", "cannot migrate from version " + std::to_string(from));
  for (int v = from; v < kSceneVersion; ++v) document = kMigrations[v - 1](std::move(document));
  document["version"] = kSceneVersion;
  return document;
}

SceneDocument readDocument(const json& document) {
  if (!document.is_object()) throw InputError("scene", "must be a JSON object, got " + shown(document));
  for (const auto& [k, v] : document.items()) {
    bool known = isSection(k);
    for (const char* a : kEnvelopeKeys) known = known || k == a;
    if (!known) throw InputError(k, "unknown section or key (known: " + knownKeys() + ")");
  }
  ifPresent(document, "schema", [&](const json& v) {
    if (!v.is_string() || v.get<std::string>() != "atoll.scene")
      throw InputError("schema", "must be \"atoll.scene\", got " + shown(v));
  });
  SceneDocument doc;
  doc.fileVersion = kSceneVersion;  // a document without a version is read as a current one
  ifPresent(document, "version", [&](const json& v) {
    doc.fileVersion = integer(v, "version");
    if (doc.fileVersion < 1 || doc.fileVersion > kSceneVersion)
      throw InputError("version", "scene version " + std::to_string(doc.fileVersion) +
                                      " is not supported (this Atoll reads 1 to " + std::to_string(kSceneVersion) + ")");
  });
  ifPresent(document, "seed", [&](const json& v) {
    if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<long long>() >= 0))
      throw InputError("seed", "must be a non-negative integer, got " + shown(v));
    doc.seed = v.get<std::uint64_t>();
  });
  for (const SectionKind& s : sceneSections()) {
    auto it = document.find(std::string(s.name));
    if (it == document.end()) continue;
    if (!it->is_object()) throw InputError(std::string(s.name), "must be an object, got " + shown(*it));
  }
  const json current = doc.fileVersion == kSceneVersion ? document : migrateScene(document, doc.fileVersion);
  for (const SectionKind& s : sceneSections()) {
    auto it = current.find(std::string(s.name));
    if (it != current.end()) doc.sections[std::string(s.name)] = *it;
  }
  return doc;
}

SceneDocument parseDocument(const std::string& text) { return readDocument(parseJsonText(text)); }

}  // namespace Atoll::io
