/// @file fuzz_vdb.cpp
/// @brief libFuzzer target: the VDB readers (a "vel" vector grid, as flows of kind "vdb" read,
/// and a "density" float grid) on any bytes, through a per-process scratch file.
#include "FuzzCommon.h"
#include "atoll/io/Vdb.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  static const AtollFuzz::ScratchFile file(".vdb");
  if (!file.write(data, size)) return 0;
  AtollFuzz::refusing([&] { (void)Atoll::io::readVdbVectorGrid(file.path(), "vel"); });
  AtollFuzz::refusing([&] { (void)Atoll::io::readVdbFloatGrid(file.path(), "density"); });
  return 0;
}
