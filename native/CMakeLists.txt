find_package(TBB REQUIRED CONFIG)
include(${CMAKE_SOURCE_DIR}/cmake/AtollOpenVDB.cmake)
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

# Presets are data (presets/erosion/*.json), compiled in so every front end has them.
file(GLOB ATOLL_PRESET_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/presets/erosion/*.json)
set(ATOLL_PRESET_ENTRIES "")
foreach(f ${ATOLL_PRESET_FILES})
  get_filename_component(n ${f} NAME_WE)
  file(READ ${f} body)
  string(APPEND ATOLL_PRESET_ENTRIES "    {\"${n}\", R\"atoll_preset(${body})atoll_preset\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${f})
endforeach()
# The built-in ecosystem definitions (presets/ecosystem/definitions.json), compiled in the same way.
set(ATOLL_ECOSYSTEM_DEFINITIONS_FILE ${CMAKE_SOURCE_DIR}/presets/ecosystem/definitions.json)
file(READ ${ATOLL_ECOSYSTEM_DEFINITIONS_FILE} ATOLL_ECOSYSTEM_DEFINITIONS)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${ATOLL_ECOSYSTEM_DEFINITIONS_FILE})
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/io/PresetData.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/PresetData.cpp @ONLY)

# One static library per layer, one folder each (docs/architecture.md), linked in one direction:
#   core -> terrain, flow, mesh -> island, erosion -> io -> pipeline -> bindings, CLI
# A layer compiles against its own headers and those of the layers it links, and no others:
# each sees native/include through a folder of its own that holds links to the allowed
# include/atoll/<layer> folders only, so an upward #include fails to compile
# (tests/native/layers checks that it does).
set(ATOLL_LAYER_ROOT ${CMAKE_CURRENT_BINARY_DIR}/layers)
function(atoll_layer name)
  cmake_parse_arguments(L "" "" "USES;PRIVATE_LIBS;PUBLIC_LIBS;EXTRA_SOURCES" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${name}/*.cpp)
  add_library(atoll_${name} STATIC ${sources} ${L_EXTRA_SOURCES})
  set(root ${ATOLL_LAYER_ROOT}/${name})
  file(MAKE_DIRECTORY ${root}/atoll)
  if(NOT EXISTS ${root}/atoll/${name})
    file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/include/atoll/${name} ${root}/atoll/${name} SYMBOLIC)
  endif()
  target_include_directories(atoll_${name} PUBLIC ${root})
  target_compile_options(atoll_${name} PRIVATE ${ATOLL_WARNINGS})
  set(uses)
  foreach(u ${L_USES})
    list(APPEND uses atoll_${u})
  endforeach()
  target_link_libraries(atoll_${name} PUBLIC ${uses} ${L_PUBLIC_LIBS} PRIVATE ${L_PRIVATE_LIBS})
  set_property(GLOBAL APPEND PROPERTY ATOLL_LAYERS atoll_${name})
endfunction()

atoll_layer(core PUBLIC_LIBS TBB::tbb glm::glm)
# Embree is opened at run time with dlopen (see src/terrain/EmbreeLibrary.cpp) so that
# the rtc* symbols of Blender's own Embree can never be interposed; only its headers are used.
atoll_layer(terrain USES core PRIVATE_LIBS ${CMAKE_DL_LIBS})
target_include_directories(atoll_terrain PRIVATE ${EMBREE_INCLUDE_DIRS})
atoll_layer(flow USES core)
atoll_layer(mesh USES core PRIVATE_LIBS OpenVDB::openvdb)  # mesh/IsoSurface.cpp: volumeToMesh
atoll_layer(island USES core)
atoll_layer(erosion USES core terrain flow mesh)
atoll_layer(ecosystem USES core flow)
# The expression's elementwise loops (Expression.cpp) vectorise only when the compiler may
# evaluate both sides of a select: floating-point exceptions are assumed not to trap. The values
# are the same IEEE operations either way; Atoll never reads the exception flags.
set_source_files_properties(src/ecosystem/Expression.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
atoll_layer(io USES core terrain flow mesh island erosion ecosystem
  PUBLIC_LIBS nlohmann_json::nlohmann_json
  PRIVATE_LIBS OpenVDB::openvdb OpenEXR::OpenEXR PNG::PNG ZLIB::ZLIB  # ZLIB: Vdb.cpp inflates ZIP chunks to check them
  EXTRA_SOURCES ${CMAKE_CURRENT_BINARY_DIR}/generated/PresetData.cpp)
atoll_layer(pipeline USES io)

# Everything, for the front ends, the tests and the benchmarks.
add_library(atoll_engine INTERFACE)
target_link_libraries(atoll_engine INTERFACE atoll_pipeline)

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
  # The pure-Python package (and its typed stubs) is copied beside the module so build/python is
  # importable; each file is copied again whenever it changes, whether or not _atoll relinks.
  file(GLOB ATOLL_PY_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/python/atoll/*.py ${CMAKE_SOURCE_DIR}/python/atoll/*.pyi
       ${CMAKE_SOURCE_DIR}/python/atoll/py.typed)
  set(ATOLL_PY_COPIES)
  foreach(f ${ATOLL_PY_FILES})
    get_filename_component(n ${f} NAME)
    add_custom_command(OUTPUT ${ATOLL_PY_DIR}/${n} DEPENDS ${f}
      COMMAND ${CMAKE_COMMAND} -E copy ${f} ${ATOLL_PY_DIR}/${n} VERBATIM)
    list(APPEND ATOLL_PY_COPIES ${ATOLL_PY_DIR}/${n})
  endforeach()
  add_custom_target(atoll_python_package ALL DEPENDS ${ATOLL_PY_COPIES})
  add_dependencies(_atoll atoll_python_package)
endif()

if(ATOLL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED CONFIG)
  file(GLOB ATOLL_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  add_executable(atoll_bench ${ATOLL_BENCH_SOURCES})
  set_target_properties(atoll_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  target_link_libraries(atoll_bench PRIVATE atoll_engine benchmark::benchmark)
endif()
