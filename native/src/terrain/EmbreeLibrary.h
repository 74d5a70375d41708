#pragma once
/// @file EmbreeLibrary.h
/// @brief Private: Embree 3 opened at run time with dlopen, never linked.
/// Blender's process carries its own Embree with the same rtc* symbol names; loading ours
/// with RTLD_LOCAL | RTLD_DEEPBIND and calling it only through these pointers means neither
/// copy can interpose the other. Only Embree's headers are included (for types and
/// signatures); nothing here references an rtc* symbol at link time.
#include <embree3/rtcore.h>

#include <string>

namespace Atoll::terrain::detail {

/// @brief The Embree functions Atoll uses, resolved with dlsym from the loaded library.
struct EmbreeApi {
  decltype(&::rtcNewDevice) newDevice = nullptr;
  decltype(&::rtcReleaseDevice) releaseDevice = nullptr;
  decltype(&::rtcGetDeviceError) getDeviceError = nullptr;
  decltype(&::rtcSetDeviceErrorFunction) setDeviceErrorFunction = nullptr;
  decltype(&::rtcGetDeviceProperty) getDeviceProperty = nullptr;
  decltype(&::rtcNewScene) newScene = nullptr;
  decltype(&::rtcReleaseScene) releaseScene = nullptr;
  decltype(&::rtcSetSceneFlags) setSceneFlags = nullptr;
  decltype(&::rtcSetSceneBuildQuality) setSceneBuildQuality = nullptr;
  decltype(&::rtcAttachGeometry) attachGeometry = nullptr;
  decltype(&::rtcCommitScene) commitScene = nullptr;
  decltype(&::rtcNewGeometry) newGeometry = nullptr;
  decltype(&::rtcReleaseGeometry) releaseGeometry = nullptr;
  decltype(&::rtcSetNewGeometryBuffer) setNewGeometryBuffer = nullptr;
  decltype(&::rtcCommitGeometry) commitGeometry = nullptr;
  decltype(&::rtcOccluded1) occluded1 = nullptr;
  decltype(&::rtcIntersect1) intersect1 = nullptr;
  decltype(&::rtcUpdateGeometryBuffer) updateGeometryBuffer = nullptr;
  decltype(&::rtcSetGeometryBuildQuality) setGeometryBuildQuality = nullptr;
  std::string libraryPath;  ///< the file that was loaded (as found by the dynamic loader)
};

/// @brief The loaded Embree API. On first use (thread-safe, once per process) dlopens
/// libembree3.so.3, trying in order: the path in the environment variable
/// ATOLL_EMBREE_LIBRARY, `lib/libembree3.so.3` beside the module that contains Atoll (found
/// with dladdr), then the plain name through the normal library search path.
/// @throws IoError naming every path tried and the loader's reason if no library loads or a
///         symbol is missing (the failure is remembered: later calls throw the same error).
const EmbreeApi& embreeApi();

/// @brief Human-readable name of an Embree error code.
std::string embreeErrorName(RTCError code);

}  // namespace Atoll::terrain::detail
