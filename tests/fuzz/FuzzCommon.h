#pragma once
/// @file FuzzCommon.h
/// @brief Shared by the libFuzzer targets of tests/fuzz: the engine's documented refusals
/// (Atoll::InputError, Atoll::IoError, any std::exception) are clean; only crashes, sanitizer
/// reports, time-outs (-timeout) and memory exhaustion (-rss_limit_mb, -malloc_limit_mb) are
/// findings.
#include <unistd.h>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <system_error>

#include "atoll/core/Error.h"

namespace AtollFuzz {

/// Runs `f`; an exception the engine documents is a clean refusal.
template <class F>
void refusing(F&& f) {
  try {
    f();
  } catch (const Atoll::InputError&) {
  } catch (const Atoll::IoError&) {
  } catch (const std::exception&) {
  }
}

inline std::string text(const uint8_t* data, std::size_t size) { return std::string(reinterpret_cast<const char*>(data), size); }

/// One scratch file per process, rewritten with every input (readers take paths).
class ScratchFile {
 public:
  explicit ScratchFile(const char* ext) {
    std::error_code ec;
    std::filesystem::path dir = std::filesystem::temp_directory_path(ec);
    if (ec) dir = "/tmp";
    path_ = (dir / ("atoll-fuzz-" + std::to_string(::getpid()) + ext)).string();
  }
  ~ScratchFile() { std::remove(path_.c_str()); }
  /// Writes the input; false (and the input is skipped) if the scratch file cannot be written.
  bool write(const uint8_t* data, std::size_t size) const {
    std::FILE* f = std::fopen(path_.c_str(), "wb");
    if (f == nullptr) return false;
    const bool ok = (size == 0 || std::fwrite(data, 1, size, f) == size);
    return std::fclose(f) == 0 && ok;
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace AtollFuzz
