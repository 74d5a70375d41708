/// @file EmbreeLibrary.cpp
/// @brief Run-time loading of Embree 3 (see EmbreeLibrary.h).
#include "EmbreeLibrary.h"

#include <dlfcn.h>

#include <cstdlib>
#include <mutex>
#include <vector>

#include "atoll/core/Error.h"

namespace Atoll::terrain::detail {
namespace {

constexpr const char* kSoname = "libembree3.so.3";
// AddressSanitizer cannot run a library opened with RTLD_DEEPBIND (it aborts the dlopen:
// google/sanitizers#611), so the sanitizer build (ATOLL_SANITIZE) opens Embree without it; it
// never runs inside Blender, where DEEPBIND keeps Blender's Embree symbols out.
#if defined(__SANITIZE_ADDRESS__)
#define ATOLL_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ATOLL_ASAN 1
#endif
#endif
#ifdef ATOLL_ASAN
constexpr int kOpenFlags = RTLD_NOW | RTLD_LOCAL;
#else
constexpr int kOpenFlags = RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND;
#endif

struct LoadState {
  EmbreeApi api;
  std::string error;  // empty on success
};

/// Directory of the shared object (or executable) that contains this code, with a trailing '/'.
const char kModuleAnchor = 0;  // any object of this module; dladdr maps it to the module file

std::string moduleDirectory() {
  Dl_info info{};
  if (dladdr(&kModuleAnchor, &info) == 0 || info.dli_fname == nullptr) return {};
  const std::string file = info.dli_fname;
  const std::size_t slash = file.rfind('/');
  return slash == std::string::npos ? std::string() : file.substr(0, slash + 1);
}

std::string lastDlError() {
  const char* e = dlerror();
  return e ? e : "unknown error";
}

template <class F>
bool resolve(void* handle, const char* name, F& out, std::string& error) {
  dlerror();
  void* p = dlsym(handle, name);
  if (p == nullptr) {
    error = std::string("symbol ") + name + " missing: " + lastDlError();
    return false;
  }
  out = reinterpret_cast<F>(p);
  return true;
}

LoadState load() {
  LoadState s;
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("ATOLL_EMBREE_LIBRARY"); env != nullptr && *env != '\0') {
    candidates.emplace_back(env);
  }
  if (const std::string dir = moduleDirectory(); !dir.empty()) candidates.push_back(dir + "lib/" + kSoname);
  candidates.emplace_back(kSoname);

  void* handle = nullptr;
  std::string tried;
  for (const std::string& path : candidates) {
    dlerror();
    handle = dlopen(path.c_str(), kOpenFlags);
    if (handle != nullptr) {
      s.api.libraryPath = path;
      break;
    }
    tried += "\n  " + path + ": " + lastDlError();
  }
  if (handle == nullptr) {
    s.error =
        std::string("cannot load the Embree 3 library (") + kSoname + "); set ATOLL_EMBREE_LIBRARY to its path. Tried:" + tried;
    return s;
  }
  std::string why;
  EmbreeApi& a = s.api;
  const bool ok =
      resolve(handle, "rtcNewDevice", a.newDevice, why) && resolve(handle, "rtcReleaseDevice", a.releaseDevice, why) &&
      resolve(handle, "rtcGetDeviceError", a.getDeviceError, why) &&
      resolve(handle, "rtcSetDeviceErrorFunction", a.setDeviceErrorFunction, why) &&
      resolve(handle, "rtcGetDeviceProperty", a.getDeviceProperty, why) && resolve(handle, "rtcNewScene", a.newScene, why) &&
      resolve(handle, "rtcReleaseScene", a.releaseScene, why) && resolve(handle, "rtcSetSceneFlags", a.setSceneFlags, why) &&
      resolve(handle, "rtcSetSceneBuildQuality", a.setSceneBuildQuality, why) &&
      resolve(handle, "rtcAttachGeometry", a.attachGeometry, why) && resolve(handle, "rtcCommitScene", a.commitScene, why) &&
      resolve(handle, "rtcNewGeometry", a.newGeometry, why) && resolve(handle, "rtcReleaseGeometry", a.releaseGeometry, why) &&
      resolve(handle, "rtcSetNewGeometryBuffer", a.setNewGeometryBuffer, why) &&
      resolve(handle, "rtcCommitGeometry", a.commitGeometry, why) && resolve(handle, "rtcOccluded1", a.occluded1, why) &&
      resolve(handle, "rtcIntersect1", a.intersect1, why) &&
      resolve(handle, "rtcUpdateGeometryBuffer", a.updateGeometryBuffer, why) &&
      resolve(handle, "rtcSetGeometryBuildQuality", a.setGeometryBuildQuality, why);
  if (!ok) {
    // The handle stays open on purpose: unloading a library we may have run code from is riskier.
    s.error = "the Embree library '" + a.libraryPath + "' is unusable: " + why;
    s.api = EmbreeApi{};
  }
  return s;
}

}  // namespace

const EmbreeApi& embreeApi() {
  static std::once_flag once;
  static LoadState state;
  // load() never throws (other than bad_alloc), so call_once always completes.
  std::call_once(once, [] { state = load(); });
  if (!state.error.empty()) throw IoError(state.error);
  return state.api;
}

std::string embreeErrorName(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "no error";
    case RTC_ERROR_UNKNOWN:
      return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
  }
  return "error " + std::to_string(static_cast<int>(code));
}

}  // namespace Atoll::terrain::detail
