#pragma once
/// @file JsonFields.h
/// @brief Strict reading of scene-file JSON: every error names the JSON path of the bad value,
/// unknown keys are errors. Shared by the parsers of every engine's section.
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "atoll/core/Vec2.h"
#include "atoll/core/Vec3.h"

namespace Atoll::io::json_fields {

using nlohmann::json;

/// @brief An nlohmann exception's message without its "[json.exception.…] " prefix, printable.
std::string plainMessage(const char* what);
/// @brief Parses JSON text; InputError("scene", ...) with the parser's message if it is not JSON.
json parseJsonText(const std::string& text);
/// @brief Throws InputError unless `obj` is an object whose keys are all in `keys`.
void allowKeys(const json& obj, const std::string& path, std::initializer_list<const char*> keys);
/// @brief What an error message shows of a bad value: its JSON type, and for a scalar its value
/// ("number 1e+308", "string \"wide\"", "boolean true", "object", "array", "null").
std::string shown(const json& j);
/// @brief A finite number.
double number(const json& j, const std::string& path);
/// @brief An integer that fits in int.
int integer(const json& j, const std::string& path);
/// @brief A boolean.
bool boolean(const json& j, const std::string& path);
/// @brief A string.
std::string text(const json& j, const std::string& path);
/// @brief A number within ±limits::kMaxLength (a coordinate, length or velocity component).
double component(const json& j, const std::string& path);
/// @brief A pair [x, y] of components.
Vec2 point(const json& j, const std::string& path);
/// @brief A list of [x, y] pairs, at most limits::kMaxStrokePoints.
std::vector<Vec2> points(const json& j, const std::string& path);
/// @brief A triple [x, y, z] of components.
Vec3 vector3(const json& j, const std::string& path);
/// @brief A list of [x, y, z] triples, at most limits::kMaxStrokePoints.
std::vector<Vec3> vectors3(const json& j, const std::string& path);
/// @brief An object (the section or sub-object at `path`); names the type it got otherwise.
const json& object(const json& j, const std::string& path);

/// @brief Calls f(value) when obj has `key` and it is not null.
template <class F>
void ifPresent(const json& obj, const char* key, F&& f) {
  auto it = obj.find(key);
  if (it != obj.end() && !it->is_null()) f(*it);
}

}  // namespace Atoll::io::json_fields
