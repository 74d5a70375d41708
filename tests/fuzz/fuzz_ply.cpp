/// @file fuzz_ply.cpp
/// @brief libFuzzer target: io::readPly on any bytes (through a per-process scratch file).
#include "FuzzCommon.h"
#include "atoll/io/Ply.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  static const AtollFuzz::ScratchFile file(".ply");
  if (!file.write(data, size)) return 0;
  AtollFuzz::refusing([&] { (void)Atoll::io::readPly(file.path()); });
  return 0;
}
