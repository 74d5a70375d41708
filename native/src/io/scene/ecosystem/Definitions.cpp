#include <filesystem>

#include "Readers.h"
#include "atoll/core/Error.h"
#include "atoll/io/EcosystemDefinitions.h"
#include "atoll/io/Presets.h"

namespace Atoll::io::ecosystem_section {

using namespace json_fields;

ecosystem::Definitions readDefinitionsAt(const json& v, std::string& source) {
  const std::string p = kRoot + ".definitions";
  if (v.is_object()) {
    source = "inline";
    return within(p, [&] { return readDefinitionsJson(v); });
  }
  if (!v.is_string())
    throw InputError(p, "must be \"default\", a definitions document or the path of a definitions file, got " + shown(v));
  const std::string name = v.get<std::string>();
  if (name == "default") {
    source = "default";
    return within(p, [&] { return readDefinitions(defaultEcosystemDefinitions()); });
  }
  if (name.empty()) throw InputError(p, "must not be an empty path");
  std::error_code ec;
  if (std::filesystem::is_directory(name, ec))
    throw IoError(p + ": cannot read ecosystem definitions file '" + name + "': it is a folder");
  source = name;
  try {
    return within(p, [&] { return readDefinitionsFile(name); });
  } catch (const IoError& e) {
    throw IoError(p + ": " + e.what());
  }
}

}  // namespace Atoll::io::ecosystem_section
