#include "atoll/io/StagedFiles.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "atoll/core/Error.h"

namespace Atoll::io {
namespace fs = std::filesystem;

namespace {
// Distinguishes the temporary names of concurrent runs in one process and across processes.
std::atomic<unsigned> stagedCounter{0};
}  // namespace

StagedFiles::StagedFiles(std::string folder) : folder_(folder.empty() ? std::string(".") : std::move(folder)) {
  std::error_code ec;
  if (fs::exists(folder_, ec)) {
    if (!fs::is_directory(folder_, ec)) throw IoError("output folder '" + folder_ + "' exists and is not a folder");
    return;
  }
  // The folders this creates, deepest first, so that a failed run removes each of them again.
  for (fs::path p = fs::absolute(folder_, ec); !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    created_.push_back(p.string());
    if (p == p.parent_path()) break;
  }
  fs::create_directories(folder_, ec);
  if (ec) throw IoError("cannot create output folder '" + folder_ + "': " + ec.message());
}

StagedFiles::~StagedFiles() {
  if (committed_) return;
  std::error_code ec;
  for (const auto& [temporary, target] : files_) fs::remove(temporary, ec);
  for (const std::string& f : created_) fs::remove(f, ec);  // only if empty: never deletes what others wrote
}

std::string StagedFiles::target(const std::string& name) const { return (fs::path(folder_) / name).string(); }

std::string StagedFiles::stage(const std::string& name) {
  const std::string path = target(name);
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(path, ec);
  if (fs::exists(st) && !fs::is_regular_file(st))
    throw IoError("cannot write '" + path + "': it exists and is not a regular file (a folder?)");
  const std::string temporary = (fs::path(folder_) / ("." + name + ".atoll-" + std::to_string(::getpid()) + "-" +
                                                      std::to_string(stagedCounter.fetch_add(1)) + ".tmp"))
                                    .string();
  files_.emplace_back(temporary, path);
  return temporary;
}

void StagedFiles::commit() {
  std::error_code ec;
  for (const auto& [temporary, target] : files_)
    if (!fs::is_regular_file(temporary, ec)) throw IoError("'" + target + "' was not written");
  for (const auto& [temporary, target] : files_) {
    fs::rename(temporary, target, ec);
    if (ec) throw IoError("cannot write '" + target + "': " + ec.message());
  }
  committed_ = true;
}

void writeTextFile(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw IoError("cannot write '" + path + "': " + std::strerror(errno));
  const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const int savedErrno = errno;
  const bool closed = std::fclose(f) == 0;
  if (!written || !closed) throw IoError("cannot write '" + path + "': " + std::strerror(written ? errno : savedErrno));
}

}  // namespace Atoll::io
