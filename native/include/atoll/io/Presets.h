#pragma once
/// @file Presets.h
/// @brief The built-in erosion presets (presets/erosion/*.json, compiled in): Table 5.1 of the
/// thesis and the multi-phenomena scene of §5.6.8; and the built-in ecosystem definitions
/// (presets/ecosystem/definitions.json, compiled in).
#include <string>
#include <vector>

namespace Atoll::io {

/// @brief Names of the built-in erosion presets, sorted.
std::vector<std::string> erosionPresetNames();
/// @brief The JSON text of a preset; InputError listing the known names if there is none.
const std::string& erosionPresetJson(const std::string& name);
/// @brief The JSON text of the built-in ecosystem definitions (docs/ecosystem-definitions.md):
/// the materials and object types of thesis chapter 3, what an ecosystem section's
/// "definitions": "default" reads.
const std::string& defaultEcosystemDefinitions();

}  // namespace Atoll::io
