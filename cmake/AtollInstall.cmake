# install() rules: the `atoll` Python package (its .py files, the native module _atoll and the
# Embree 3 library _atoll opens at run time) and the `atoll` CLI.
#
# Under scikit-build-core (pyproject.toml, SKBUILD set) the install prefix is the wheel's platlib:
# the package goes to atoll/ and the CLI to the wheel's scripts folder (bin/ once installed).
# A plain `cmake --install <build> --prefix <dir>` puts the package under
# <dir>/lib/python3.X/site-packages/atoll and the CLI under <dir>/bin.
#
# Layout of the installed package, which the engine relies on:
#   atoll/*.py (and typed stubs *.pyi, py.typed, where present)
#   atoll/_atoll.<abi>.so        RUNPATH $ORIGIN/lib
#   atoll/lib/libembree3.so.3    opened with dlopen from _atoll's own folder (EmbreeLibrary.cpp)
# The other shared libraries (OpenVDB 10, OpenEXR, ...) are bundled afterwards by auditwheel
# (scripts/build_extension.py), which renames them so they cannot collide with Blender's.

include(GNUInstallDirs)

# The version lives in project(atoll VERSION ...); the package and the extension manifest repeat
# it and must agree (tests/python/test_packaging.py checks the same).
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/python/atoll/__init__.py ${PROJECT_SOURCE_DIR}/blender_manifest.toml)
file(STRINGS ${PROJECT_SOURCE_DIR}/python/atoll/__init__.py _atoll_init_version REGEX "^__version__ *=")
string(REGEX REPLACE "^__version__ *= *\"([^\"]*)\".*" "\\1" _atoll_init_version "${_atoll_init_version}")
file(STRINGS ${PROJECT_SOURCE_DIR}/blender_manifest.toml _atoll_manifest_version REGEX "^version *=")
string(REGEX REPLACE "^version *= *\"([^\"]*)\".*" "\\1" _atoll_manifest_version "${_atoll_manifest_version}")
foreach(_atoll_v IN ITEMS _atoll_init_version _atoll_manifest_version)
  if(NOT "${${_atoll_v}}" STREQUAL "${PROJECT_VERSION}")
    set(_atoll_msg "Version mismatch: CMakeLists.txt says ${PROJECT_VERSION}, "
        "python/atoll/__init__.py says '${_atoll_init_version}', "
        "blender_manifest.toml says '${_atoll_manifest_version}'")
    if(SKBUILD)
      message(FATAL_ERROR ${_atoll_msg})
    else()
      message(WARNING ${_atoll_msg})
    endif()
    break()
  endif()
endforeach()

if(SKBUILD)
  # Set on every configure: scikit-build-core stages each wheel in a new folder.
  set(ATOLL_INSTALL_PYTHON_DIR "atoll")
  set(ATOLL_INSTALL_BIN_DIR "${SKBUILD_SCRIPTS_DIR}")
else()
  find_package(Python3 QUIET COMPONENTS Interpreter)
  if(Python3_FOUND)
    set(_atoll_pyver "${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}")
  else()
    set(_atoll_pyver "3")
  endif()
  set(ATOLL_INSTALL_PYTHON_DIR "${CMAKE_INSTALL_LIBDIR}/python${_atoll_pyver}/site-packages/atoll" CACHE STRING
      "Where the atoll Python package is installed (relative to the install prefix)")
  set(ATOLL_INSTALL_BIN_DIR "${CMAKE_INSTALL_BINDIR}" CACHE STRING "Where the atoll CLI is installed")
endif()

if(TARGET atoll_cli)
  install(TARGETS atoll_cli RUNTIME DESTINATION ${ATOLL_INSTALL_BIN_DIR} COMPONENT cli)
endif()

if(TARGET _atoll)
  install(TARGETS _atoll LIBRARY DESTINATION ${ATOLL_INSTALL_PYTHON_DIR} COMPONENT python)
  file(GLOB _atoll_py_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/atoll/*.py
       ${PROJECT_SOURCE_DIR}/python/atoll/*.pyi ${PROJECT_SOURCE_DIR}/python/atoll/py.typed)
  install(FILES ${_atoll_py_files} DESTINATION ${ATOLL_INSTALL_PYTHON_DIR} COMPONENT python)

  # Embree is not a link dependency of _atoll (nothing would find it to bundle it): install the
  # real file under its SONAME where EmbreeLibrary.cpp looks first.
  find_package(embree 3 REQUIRED CONFIG)
  if(EMBREE_LIBRARY AND EXISTS "${EMBREE_LIBRARY}")
    set(ATOLL_EMBREE_LIBRARY "${EMBREE_LIBRARY}" CACHE FILEPATH "The Embree 3 library bundled into atoll/lib")
  else()
    find_library(ATOLL_EMBREE_LIBRARY NAMES libembree3.so.3 embree3 REQUIRED)
  endif()
  get_filename_component(_atoll_embree_real "${ATOLL_EMBREE_LIBRARY}" REALPATH)
  install(FILES "${_atoll_embree_real}" DESTINATION ${ATOLL_INSTALL_PYTHON_DIR}/lib
          RENAME libembree3.so.3 PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE
          GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE COMPONENT python)
endif()
