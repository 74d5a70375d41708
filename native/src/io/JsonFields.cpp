#include "atoll/io/JsonFields.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <set>
#include <vector>

#include "atoll/core/Error.h"
#include "atoll/core/Limits.h"

namespace Atoll::io::json_fields {
namespace {
std::string typeName(const json& j) { return j.type_name(); }

// Line and column (from 1) of byte `at` of `text`.
std::string position(const std::string& text, std::size_t at) {
  std::size_t line = 1, column = 1;
  for (std::size_t k = 0; k < at && k < text.size(); ++k) {
    if (text[k] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

// One pass over the text before any parsing: nesting depth and numbers that no double holds.
// Linear and non-recursive, so no document can exhaust the stack or run long here.
void scanDocument(const std::string& text) {
  int depth = 0;
  bool inString = false, escaped = false;
  for (std::size_t k = 0; k < text.size(); ++k) {
    const char c = text[k];
    if (inString) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        inString = false;
      }
      continue;
    }
    if (c == '"') {
      inString = true;
    } else if (c == '{' || c == '[') {
      if (++depth > limits::kMaxJsonDepth)
        throw InputError("scene",
                         "is nested deeper than " + std::to_string(limits::kMaxJsonDepth) + " levels at " + position(text, k));
    } else if (c == '}' || c == ']') {
      --depth;
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      std::size_t end = k;
      while (end < text.size() && text[end] != '\0' && std::strchr("0123456789+-.eE", text[end]) != nullptr) ++end;
      const std::string token = text.substr(k, std::min<std::size_t>(end - k, 64));
      errno = 0;
      const double v = std::strtod(token.c_str(), nullptr);
      if (errno == ERANGE && std::isinf(v))
        throw InputError("scene", "the number " + token + " at " + position(text, k) + " is too large for a double");
      k = end - 1;
    }
  }
}

// The JSON path of the value being parsed, for duplicate keys: object keys and array indices.
class PathTracker {
 public:
  bool operator()(int /*depth*/, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        frames_.push_back({event == json::parse_event_t::array_start, 0, {}, {}});
        break;
      case json::parse_event_t::key: {
        Frame& f = frames_.back();
        f.key = parsed.get<std::string>();
        if (!f.keys.insert(f.key).second) throw InputError(path(), "is given twice");
        break;
      }
      case json::parse_event_t::value:
        countElement();
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        frames_.pop_back();
        countElement();
        break;
    }
    return true;
  }

 private:
  // No list in a scene is longer than a stroke: a longer one is refused while it is read.
  void countElement() {
    if (frames_.empty() || !frames_.back().isArray) return;
    if (++frames_.back().index > limits::kMaxStrokePoints) {
      std::string p = path();
      p.erase(p.rfind('['));
      throw InputError(p.empty() ? "scene" : p, "has " + std::to_string(limits::kMaxStrokePoints + 1) +
                                                    " or more elements, at most " + std::to_string(limits::kMaxStrokePoints) +
                                                    " (the most points of a stroke)");
    }
  }
  struct Frame {
    bool isArray;
    std::size_t index;
    std::string key;
    std::set<std::string> keys;
  };
  std::string path() const {
    std::string p;
    for (const Frame& f : frames_) {
      if (f.isArray) {
        p += '[';
        p += std::to_string(f.index);
        p += ']';
      } else {
        if (!p.empty()) p += '.';
        p += f.key;
      }
    }
    return p;
  }
  std::vector<Frame> frames_;
};

}  // namespace

// nlohmann's messages without their "[json.exception.parse_error.101] " prefix.
std::string plainMessage(const char* what) {
  std::string m(what);
  if (m.rfind("[json.exception.", 0) == 0) {
    const std::size_t close = m.find("] ");
    if (close != std::string::npos) m = m.substr(close + 2);
  }
  // The parser quotes what it last read, which may be any bytes: keep the message printable
  // and valid UTF-8 (Python decodes it).
  std::string out;
  for (unsigned char c : m) {
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    }
  }
  return out;
}

// What a message shows of a bad value: a number as %g, a short string quoted, else its type.
std::string shown(const json& j) {
  if (j.is_number()) return "number " + valueText(j.get<double>());
  if (j.is_string()) {
    const std::string t = j.get<std::string>();
    return "string \"" + (t.size() > 40 ? t.substr(0, 40) + "..." : t) + "\"";
  }
  if (j.is_boolean()) return j.get<bool>() ? "boolean true" : "boolean false";
  return typeName(j);
}

json parseJsonText(const std::string& text) {
  if (text.size() > limits::kMaxDocumentBytes)
    throw InputError("scene", "is " + std::to_string(text.size()) + " bytes long, at most " +
                                  std::to_string(limits::kMaxDocumentBytes) + " (64 MiB)");
  scanDocument(text);
  try {
    PathTracker tracker;
    return json::parse(text, std::ref(tracker));
  } catch (const json::parse_error& e) {
    throw InputError("scene", "is not valid JSON: " + plainMessage(e.what()));
  } catch (const json::exception& e) {
    throw InputError("scene", "is not valid JSON: " + plainMessage(e.what()));
  }
}

void allowKeys(const json& obj, const std::string& path, std::initializer_list<const char*> keys) {
  if (!obj.is_object()) throw InputError(path, "must be an object, got " + typeName(obj));
  std::set<std::string> allowed(keys.begin(), keys.end());
  for (const auto& [k, v] : obj.items()) {
    if (!allowed.count(k)) {
      std::string list;
      for (const char* a : keys) list += std::string(list.empty() ? "" : ", ") + a;
      throw InputError(path.empty() ? k : path + "." + k, "unknown key (known keys: " + list + ")");
    }
  }
}

double number(const json& j, const std::string& path) {
  if (!j.is_number()) throw InputError(path, "must be a number, got " + shown(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw InputError(path, "must be a finite number");
  return v;
}

int integer(const json& j, const std::string& path) {
  if (!j.is_number_integer()) throw InputError(path, "must be an integer, got " + shown(j));
  const bool fits = j.is_number_unsigned() ? j.get<std::uint64_t>() <= 2147483647ULL
                                           : j.get<long long>() >= -2147483647LL && j.get<long long>() <= 2147483647LL;
  if (!fits) throw InputError(path, "must be an integer in [-2147483647, 2147483647], got " + shown(j));
  return static_cast<int>(j.get<long long>());
}

double component(const json& j, const std::string& path) {
  const double v = number(j, path);
  if (std::abs(v) > limits::kMaxLength)
    throw InputError(path, "must be within ±" + valueText(limits::kMaxLength) +
                               " (the largest coordinate or length Atoll accepts), got " + valueText(v));
  return v;
}

Vec2 point(const json& j, const std::string& path) {
  if (!j.is_array() || j.size() != 2)
    throw InputError(path, "must be a pair [x, y], got " + (j.is_array() ? std::to_string(j.size()) + " values" : shown(j)));
  return {component(j[0], path + "[0]"), component(j[1], path + "[1]")};
}

Vec3 vector3(const json& j, const std::string& path) {
  if (!j.is_array() || j.size() != 3)
    throw InputError(path, "must be a triple [x, y, z], got " + (j.is_array() ? std::to_string(j.size()) + " values" : shown(j)));
  return {component(j[0], path + "[0]"), component(j[1], path + "[1]"), component(j[2], path + "[2]")};
}

std::vector<Vec3> vectors3(const json& j, const std::string& path) {
  if (!j.is_array()) throw InputError(path, "must be a list of [x, y, z] points, got " + typeName(j));
  limits::requireStrokeSize(j.size(), path);
  std::vector<Vec3> out;
  out.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) out.push_back(vector3(j[i], path + "[" + std::to_string(i) + "]"));
  return out;
}

std::vector<Vec2> points(const json& j, const std::string& path) {
  if (!j.is_array()) throw InputError(path, "must be a list of [x, y] pairs, got " + typeName(j));
  limits::requireStrokeSize(j.size(), path);
  std::vector<Vec2> out;
  out.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) out.push_back(point(j[i], path + "[" + std::to_string(i) + "]"));
  return out;
}

const json& object(const json& j, const std::string& path) {
  if (!j.is_object()) throw InputError(path, "must be an object, got " + typeName(j));
  return j;
}

bool boolean(const json& j, const std::string& path) {
  if (!j.is_boolean()) throw InputError(path, "must be true or false, got " + shown(j));
  return j.get<bool>();
}

std::string text(const json& j, const std::string& path) {
  if (!j.is_string()) throw InputError(path, "must be a string, got " + shown(j));
  return j.get<std::string>();
}

}  // namespace Atoll::io::json_fields
