// Compiled by the "layers" tests (tests/native/CMakeLists.txt): against the terrain layer it must
// fail, since io/ lies above terrain/; against the io layer it must compile.
#include "atoll/io/Vdb.h"

int atollLayerProbe() { return 0; }
