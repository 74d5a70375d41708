# OpenVDB 10 by version, not by path: the module Debian ships (its FindOpenVDB.cmake) is found
# through the CMake module path, and the process-safety argument (docs/install.md) depends on the
# engine carrying OpenVDB 10, never Blender's 12.
find_path(ATOLL_OPENVDB_CMAKE_DIR FindOpenVDB.cmake PATH_SUFFIXES lib/cmake/OpenVDB lib/x86_64-linux-gnu/cmake/OpenVDB
  PATHS ${CMAKE_SYSTEM_PREFIX_PATH} /usr /usr/local)
if(ATOLL_OPENVDB_CMAKE_DIR)
  list(APPEND CMAKE_MODULE_PATH ${ATOLL_OPENVDB_CMAKE_DIR})
endif()
find_package(OpenVDB 10 REQUIRED)
if(NOT OpenVDB_VERSION VERSION_GREATER_EQUAL 10 OR NOT OpenVDB_VERSION VERSION_LESS 11)
  message(FATAL_ERROR "Atoll needs OpenVDB 10.x (found ${OpenVDB_VERSION}): see docs/install.md")
endif()
