cmake_minimum_required(VERSION 3.22)
project(atoll VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# Atoll lives inside Blender's process: nothing but PyInit__atoll may leak out.
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

# Blender 4.2+ itself requires x86-64-v2 (SSE4.2): floor/ceil/round inline as single instructions.
# No FMA (x86-64-v3), so results stay bit-identical to the baseline build. sqrt never sets errno
# here, which lets the compiler vectorise it; no value changes.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  add_compile_options(-march=x86-64-v2)
endif()
add_compile_options(-fno-math-errno)

option(ATOLL_WERROR "Treat warnings as errors" OFF)
option(ATOLL_BUILD_TESTS "Build the native tests" ON)
option(ATOLL_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(ATOLL_BUILD_PYTHON "Build the _atoll Python module" ON)

add_subdirectory(native)
if(ATOLL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/native)
endif()
