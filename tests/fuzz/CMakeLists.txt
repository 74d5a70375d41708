# libFuzzer targets (ATOLL_FUZZ=ON, clang, with ATOLL_SANITIZE=ON): one per tests/fuzz/fuzz_*.cpp,
# built to bin/fuzz_<name>. The engine library carries the coverage instrumentation
# (-fsanitize=fuzzer-no-link); only the targets link libFuzzer's main (-fsanitize=fuzzer).
# Run them through scripts/fuzz.sh; see docs/robustness.md.
get_property(ATOLL_LAYER_TARGETS GLOBAL PROPERTY ATOLL_LAYERS)
foreach(layer ${ATOLL_LAYER_TARGETS})
  target_compile_options(${layer} PRIVATE -fsanitize=fuzzer-no-link)
endforeach()

find_package(nlohmann_json REQUIRED CONFIG)
set(ATOLL_FUZZ_WARNINGS -Wall -Wextra -Wpedantic)
if(ATOLL_WERROR)
  list(APPEND ATOLL_FUZZ_WARNINGS -Werror)
endif()
file(GLOB ATOLL_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${ATOLL_FUZZ_SOURCES})
  get_filename_component(n ${src} NAME_WE)
  add_executable(${n} ${src})
  set_target_properties(${n} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  target_compile_options(${n} PRIVATE ${ATOLL_FUZZ_WARNINGS} -fsanitize=fuzzer)
  target_link_options(${n} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${n} PRIVATE atoll_engine nlohmann_json::nlohmann_json)
endforeach()

# Writes the VDB seeds (a "vel" vec3s grid and a "density" float grid) of tests/fuzz/corpus/vdb.
include(${CMAKE_SOURCE_DIR}/cmake/AtollOpenVDB.cmake)
add_executable(make_vdb_seed make_vdb_seed.cpp)
set_target_properties(make_vdb_seed PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
target_compile_options(make_vdb_seed PRIVATE ${ATOLL_FUZZ_WARNINGS})
target_link_libraries(make_vdb_seed PRIVATE atoll_engine OpenVDB::openvdb)
