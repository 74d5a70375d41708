list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB /usr/local/lib/cmake/OpenVDB)
find_package(TBB REQUIRED CONFIG)
find_package(OpenVDB REQUIRED)
find_package(OpenEXR REQUIRED CONFIG)
find_package(embree 3 REQUIRED CONFIG)
find_package(glm REQUIRED CONFIG)
find_package(nlohmann_json REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)  # io/Vdb.cpp inflates ZIP chunks to check them before OpenVDB reads a grid

set(ATOLL_WARNINGS -Wall -Wextra -Wpedantic)
if(ATOLL_WERROR)
  list(APPEND ATOLL_WARNINGS -Werror)
endif()

# One folder per layer/engine; each adds its sources by glob so the layout is the build.
file(GLOB ATOLL_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/src/core/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/terrain/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/island/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/erosion/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/mesh/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/io/*.cpp)

# Presets are data (presets/erosion/*.json), compiled in so every front end has them.
file(GLOB ATOLL_PRESET_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/presets/erosion/*.json)
set(ATOLL_PRESET_ENTRIES "")
foreach(f ${ATOLL_PRESET_FILES})
  get_filename_component(n ${f} NAME_WE)
  file(READ ${f} body)
  string(APPEND ATOLL_PRESET_ENTRIES "    {\"${n}\", R\"atoll_preset(${body})atoll_preset\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${f})
endforeach()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/io/PresetData.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/PresetData.cpp @ONLY)
list(APPEND ATOLL_SOURCES ${CMAKE_CURRENT_BINARY_DIR}/generated/PresetData.cpp)

add_library(atoll_engine STATIC ${ATOLL_SOURCES})
target_include_directories(atoll_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(atoll_engine PRIVATE ${ATOLL_WARNINGS})
target_link_libraries(atoll_engine
  PUBLIC TBB::tbb nlohmann_json::nlohmann_json glm::glm
  PRIVATE OpenVDB::openvdb OpenEXR::OpenEXR PNG::PNG ZLIB::ZLIB ${CMAKE_DL_LIBS})
# Embree is opened at run time with dlopen (see src/terrain/EmbreeLibrary.cpp) so that
# the rtc* symbols of Blender's own Embree can never be interposed; only its headers are used.
target_include_directories(atoll_engine PRIVATE ${EMBREE_INCLUDE_DIRS})

add_executable(atoll_cli cli/main.cpp)
set_target_properties(atoll_cli PROPERTIES OUTPUT_NAME atoll RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
target_compile_options(atoll_cli PRIVATE ${ATOLL_WARNINGS})
target_link_libraries(atoll_cli PRIVATE atoll_engine CLI11::CLI11)

if(ATOLL_BUILD_PYTHON)
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 REQUIRED CONFIG)
  file(GLOB ATOLL_BINDINGS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/*.cpp)
  pybind11_add_module(_atoll MODULE ${ATOLL_BINDINGS})
  target_link_libraries(_atoll PRIVATE atoll_engine)
  target_compile_options(_atoll PRIVATE ${ATOLL_WARNINGS})
  set(ATOLL_PY_DIR ${CMAKE_BINARY_DIR}/python/atoll)
  set_target_properties(_atoll PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${ATOLL_PY_DIR}
    BUILD_RPATH "$ORIGIN/lib"
    INSTALL_RPATH "$ORIGIN/lib")
  target_link_options(_atoll PRIVATE
    -Wl,--exclude-libs,ALL
    -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/python/exports.map)
  # The pure-Python package is copied beside the module so build/python is importable.
  file(GLOB ATOLL_PY_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/python/atoll/*.py)
  foreach(f ${ATOLL_PY_FILES})
    get_filename_component(n ${f} NAME)
    add_custom_command(TARGET _atoll POST_BUILD
      COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${ATOLL_PY_DIR}/${n})
  endforeach()
endif()

if(ATOLL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED CONFIG)
  file(GLOB ATOLL_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  add_executable(atoll_bench ${ATOLL_BENCH_SOURCES})
  set_target_properties(atoll_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  target_link_libraries(atoll_bench PRIVATE atoll_engine benchmark::benchmark)
endif()
