#pragma once
/// @file StagedFiles.h
/// @brief Atomic outputs: every file of a run is written under a temporary name beside its
/// target and renamed into place only when all of them are complete, so that a failed run
/// (bad input found late, a full disk, a target that is a folder) leaves the output folder as
/// it was.
#include <string>
#include <vector>

namespace Atoll::io {

/// @brief The files one run writes into one folder, staged until commit().
class StagedFiles {
 public:
  /// @brief Creates `folder` (and its parents) if needed; a folder created here is removed
  /// again if the run fails. @throws IoError if it cannot be created.
  explicit StagedFiles(std::string folder);
  /// @brief Removes every staged temporary file (and the folder if this object created it)
  /// unless commit() succeeded.
  ~StagedFiles();
  StagedFiles(const StagedFiles&) = delete;
  StagedFiles& operator=(const StagedFiles&) = delete;

  /// @brief Reserves `name` in the folder; returns the temporary path to write it to.
  /// @throws IoError if the target exists and is not a regular file (a folder, say).
  std::string stage(const std::string& name);
  /// @brief The final path of a staged name.
  std::string target(const std::string& name) const;
  /// @brief Checks that every staged file was written, then renames them all into place.
  /// @throws IoError naming the file if one is missing or cannot be renamed.
  void commit();

 private:
  std::string folder_;
  std::vector<std::string> created_;  ///< folders this created, deepest first
  bool committed_ = false;
  std::vector<std::pair<std::string, std::string>> files_;  // temporary, target
};

/// @brief Writes `text` to `path`, checking every step. @throws IoError naming the path.
void writeTextFile(const std::string& path, const std::string& text);

/// @brief Writes one file atomically: `write(temporaryPath)` then a rename onto `path`.
template <class Write>
void writeAtomically(const std::string& path, Write&& write);

}  // namespace Atoll::io

#include <filesystem>

namespace Atoll::io {

template <class Write>
void writeAtomically(const std::string& path, Write&& write) {
  const std::filesystem::path p(path);
  StagedFiles staged(p.has_parent_path() ? p.parent_path().string() : std::string("."));
  write(staged.stage(p.filename().string()));
  staged.commit();
}

}  // namespace Atoll::io
