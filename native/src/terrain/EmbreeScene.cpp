/// @file EmbreeScene.cpp
/// @brief One Embree triangle scene (see EmbreeScene.h).
#include "EmbreeScene.h"

#include <cstring>
#include <limits>
#include <mutex>
#include <string>

#include "EmbreeLibrary.h"
#include "atoll/core/Error.h"

namespace Atoll::terrain::detail {
namespace {

// Collects the first message Embree reports through its error callback (any thread).
struct ErrorSink {
  std::mutex mutex;
  std::string message;
};

void onEmbreeError(void* user, RTCError code, const char* str) {
  auto* sink = static_cast<ErrorSink*>(user);
  std::lock_guard<std::mutex> lock(sink->mutex);
  if (sink->message.empty()) sink->message = embreeErrorName(code) + (str ? std::string(": ") + str : "");
}

RTCRay makeRay(const float org[3], const float dir[3], float tnear, float tfar) {
  RTCRay ray;
  ray.org_x = org[0];
  ray.org_y = org[1];
  ray.org_z = org[2];
  ray.tnear = tnear;
  ray.dir_x = dir[0];
  ray.dir_y = dir[1];
  ray.dir_z = dir[2];
  ray.time = 0.0f;
  ray.tfar = tfar;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
  return ray;
}

}  // namespace

struct EmbreeScene::Impl {
  const EmbreeApi* api = nullptr;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  RTCGeometry geometry = nullptr;
  float* vertices = nullptr;
  ErrorSink sink;

  void check(const char* stage) {
    const RTCError code = api->getDeviceError(device);
    std::lock_guard<std::mutex> lock(sink.mutex);
    if (code != RTC_ERROR_NONE || !sink.message.empty()) {
      std::string why = sink.message.empty() ? embreeErrorName(code) : sink.message;
      sink.message.clear();
      throw IoError(std::string("Embree failed while ") + stage + ": " + why);
    }
  }

  ~Impl() {
    if (geometry) api->releaseGeometry(geometry);
    if (scene) api->releaseScene(scene);
    if (device) api->releaseDevice(device);
  }
};

EmbreeScene::EmbreeScene(const float* positions, std::size_t vertexCount, const std::uint32_t* triangles,
                         std::size_t triangleCount, bool movable)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.api = &embreeApi();
  const EmbreeApi& api = *m.api;
  m.device = api.newDevice("verbose=0");
  if (!m.device) throw IoError("Embree could not create a device: " + embreeErrorName(api.getDeviceError(nullptr)));
  api.setDeviceErrorFunction(m.device, onEmbreeError, &m.sink);
  m.scene = api.newScene(m.device);
  m.check("creating the scene");
  api.setSceneFlags(m.scene, movable ? RTCSceneFlags(RTC_SCENE_FLAG_DYNAMIC | RTC_SCENE_FLAG_ROBUST) : RTC_SCENE_FLAG_ROBUST);
  api.setSceneBuildQuality(m.scene, movable ? RTC_BUILD_QUALITY_LOW : RTC_BUILD_QUALITY_MEDIUM);
  m.geometry = api.newGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  m.check("creating the triangle geometry");
  if (movable) api.setGeometryBuildQuality(m.geometry, RTC_BUILD_QUALITY_REFIT);
  // Embree may read 16 bytes at the last vertex: one spare vertex at the end.
  m.vertices = static_cast<float*>(
      api.setNewGeometryBuffer(m.geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), vertexCount + 1));
  void* ib =
      api.setNewGeometryBuffer(m.geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(std::uint32_t), triangleCount);
  m.check("allocating the mesh buffers");
  if (!m.vertices || !ib) throw IoError("Embree could not allocate the mesh buffers");
  std::memcpy(m.vertices, positions, 3 * vertexCount * sizeof(float));
  std::memset(m.vertices + 3 * vertexCount, 0, 3 * sizeof(float));
  std::memcpy(ib, triangles, 3 * triangleCount * sizeof(std::uint32_t));
  api.commitGeometry(m.geometry);
  api.attachGeometry(m.scene, m.geometry);
  api.commitScene(m.scene);
  m.check("building the BVH");
}

EmbreeScene::~EmbreeScene() = default;

std::optional<EmbreeScene::Hit> EmbreeScene::firstHit(const float org[3], const float dir[3], float tnear, float tfar) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray = makeRay(org, dir, tnear, tfar);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  impl_->api->intersect1(impl_->scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  return Hit{rh.ray.tfar, rh.hit.primID};
}

bool EmbreeScene::occluded(const float org[3], const float dir[3], float tnear, float tfar) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray = makeRay(org, dir, tnear, tfar);
  impl_->api->occluded1(impl_->scene, &context, &ray);
  return !(ray.tfar >= 0.0f);  // Embree sets tfar to -inf on occlusion
}

float* EmbreeScene::vertices() { return impl_->vertices; }

void EmbreeScene::refit() {
  Impl& m = *impl_;
  m.api->updateGeometryBuffer(m.geometry, RTC_BUFFER_TYPE_VERTEX, 0);
  m.api->commitGeometry(m.geometry);
  m.api->commitScene(m.scene);
  m.check("refitting the BVH");
}

}  // namespace Atoll::terrain::detail
