#pragma once
/// @file Error.h
/// @brief Typed errors thrown by the engine. Messages name the offending field and value.
#include <cstdio>
#include <stdexcept>
#include <string>

namespace Atoll {

/// @brief An input is malformed or out of range; maps to Python's ValueError.
class InputError : public std::invalid_argument {
 public:
  /// @param field dotted path of the bad input (e.g. "island.rings[2]").
  InputError(std::string field, const std::string& what)
      : std::invalid_argument(field + ": " + what), field_(std::move(field)), detail_(what) {}
  /// @brief Dotted path of the bad input.
  const std::string& field() const noexcept { return field_; }
  /// @brief What is wrong with it (the message without the field).
  const std::string& detail() const noexcept { return detail_; }

 private:
  std::string field_;
  std::string detail_;
};

/// @brief Runs f(); an InputError it throws gets `prefix` in front of its field. Engine objects
/// name their fields as the scene section does ("area", "strokes[0].width"); the reader that
/// knows where the section sits places them at their JSON path ("erosion.emitter.area").
template <class F>
auto within(const std::string& prefix, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const InputError& e) {
    throw InputError(prefix + (e.field().empty() || e.field()[0] == '[' ? "" : ".") + e.field(), e.detail());
  }
}

/// @brief A file could not be read or written; maps to Python's OSError.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// @brief A long job was cancelled through its CancelToken.
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("cancelled") {}
};

/// @brief A number as error messages show it (printf "%g": "0.5", "1e+07", "nan", "-inf").
inline std::string valueText(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

/// @brief Grid indices as error messages show them: "(i, j, k)".
inline std::string indexText(int i, int j, int k) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "(%d, %d, %d)", i, j, k);
  return buf;
}

}  // namespace Atoll
