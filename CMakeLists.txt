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
option(ATOLL_SANITIZE "Compile and link everything with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(ATOLL_FUZZ "Build the libFuzzer targets tests/fuzz/fuzz_*.cpp (clang; needs ATOLL_SANITIZE)" OFF)

# Sanitizer build (scripts/build_sanitized.sh, docs/robustness.md): everything, the engine, the
# CLI, the tests and the fuzz targets, carries ASan + UBSan; any UB report aborts.
if(ATOLL_SANITIZE)
  set(ATOLL_SANITIZER_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined
      -fno-omit-frame-pointer -g -O1)
  add_compile_options(${ATOLL_SANITIZER_FLAGS})
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    # Third-party headers excused from single checks (each entry says why).
    add_compile_options(-fsanitize-ignorelist=${CMAKE_SOURCE_DIR}/tests/sanitizer-ignorelist.txt)
  endif()
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined)
endif()
if(ATOLL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "ATOLL_FUZZ needs clang (libFuzzer); configure with CXX=clang++")
  endif()
  if(NOT ATOLL_SANITIZE)
    # The engine carries libFuzzer's coverage instrumentation; the sanitizer runtimes supply its
    # hooks to the executables that are not fuzz targets (CLI, tests).
    message(FATAL_ERROR "ATOLL_FUZZ needs ATOLL_SANITIZE=ON")
  endif()
endif()

add_subdirectory(native)
include(cmake/AtollInstall.cmake)
if(ATOLL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/native)
endif()
if(ATOLL_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
