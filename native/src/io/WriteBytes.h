#pragma once
/// @file WriteBytes.h
/// @brief Private to the file writers of src/io (Ply.cpp, Vdb.cpp): writes a finished file
/// image to its path and checks every step, so a failed or short write (the path is a
/// directory, the disk is full, EFBIG, an I/O error on close) is an IoError naming the path and
/// the reason rather than a silently truncated file. Writes to the path itself: callers that
/// want atomic replacement write to a temporary name and rename.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "atoll/core/Error.h"

namespace Atoll::io::detail {

inline void writeBytes(const std::string& path, const std::string& bytes, const char* kind) {
  auto fail = [&](int err) {
    throw IoError(std::string("cannot write ") + kind + " file '" + path + "': " + std::strerror(err ? err : EIO));
  };
  errno = 0;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) fail(errno);
  errno = 0;
  const std::size_t written = bytes.empty() ? 0 : std::fwrite(bytes.data(), 1, bytes.size(), f);
  if (written != bytes.size()) {
    const int err = errno;
    std::fclose(f);
    fail(err);
  }
  errno = 0;
  if (std::fflush(f) != 0) {
    const int err = errno;
    std::fclose(f);
    fail(err);
  }
  errno = 0;
  if (std::fclose(f) != 0) fail(errno);
}

}  // namespace Atoll::io::detail
