find_package(GTest REQUIRED)
find_package(ZLIB REQUIRED)
file(GLOB ATOLL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(atoll_tests ${ATOLL_TEST_SOURCES})
set_target_properties(atoll_tests PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
target_compile_options(atoll_tests PRIVATE ${ATOLL_WARNINGS})
target_link_libraries(atoll_tests PRIVATE atoll_engine GTest::gtest GTest::gtest_main ZLIB::ZLIB)
# Tests that read committed data (e.g. the VDB seeds of tests/fuzz/corpus/vdb) find it here.
target_compile_definitions(atoll_tests PRIVATE ATOLL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(atoll_tests DISCOVERY_TIMEOUT 60)

# The build enforces the layers' direction (native/CMakeLists.txt): a file of the terrain layer
# that includes an io header does not compile (g++: "No such file", clang: "file not found"), while
# the same file does in the io layer.
add_library(atoll_layer_violation OBJECT EXCLUDE_FROM_ALL layers/upward_include.cpp)
target_link_libraries(atoll_layer_violation PRIVATE atoll_terrain)
add_library(atoll_layer_control OBJECT EXCLUDE_FROM_ALL layers/upward_include.cpp)
target_link_libraries(atoll_layer_control PRIVATE atoll_io)
add_test(NAME layers.upward_include_fails
         COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target atoll_layer_violation)
set_tests_properties(layers.upward_include_fails PROPERTIES PASS_REGULAR_EXPRESSION "atoll/io/Vdb.h.*(No such file|file not found)")
add_test(NAME layers.same_include_compiles_in_io
         COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target atoll_layer_control)
