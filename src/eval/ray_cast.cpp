// Ray-cast ground truth with Embree 3 (issue 3). "First hit at the point, within eps" is asked as
// an occlusion query on the segment [0, distance - eps]: Embree may stop at any hit, which is
// cheaper than finding the first one, and the answer is the same.
#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/eval.h"
#include "core/projection.h"
#include "core/parallel_for.h"

namespace pointvis {
namespace {

const char* embree_error_name(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE: return "no error";
    case RTC_ERROR_UNKNOWN: return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
  }
  return "unrecognised error";
}

ErrorLocation embree_location() { return in_file("<embree>"); }

// Rays per work item at least: large enough that handing out work costs nothing, small enough
// that threads finish together.
constexpr std::size_t kChunk = 4096;

}  // namespace

struct RayCaster::Scene {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  double diagonal = 0;
  std::mutex error_mutex;
  std::string last_error;  // Embree's own text, from the error callback

  ~Scene() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }

  static void on_error(void* user, RTCError code, const char* text) {
    auto* self = static_cast<Scene*>(user);
    std::lock_guard lock(self->error_mutex);
    self->last_error = std::string(embree_error_name(code)) + (text ? std::string(": ") + text : std::string());
  }

  /// Throws when the device holds an error, naming `what` was being done.
  void check(const char* what) {
    const RTCError code = rtcGetDeviceError(device);
    if (code == RTC_ERROR_NONE) return;
    std::string message;
    {
      std::lock_guard lock(error_mutex);
      message = last_error.empty() ? embree_error_name(code) : last_error;
    }
    throw_bad_input(embree_location(), std::string(what) + " failed: " + message);
  }
};

RayCaster::RayCaster(const Mesh& mesh) : scene_(std::make_unique<Scene>()) {
  const std::size_t vertices = mesh.positions.size();
  if (vertices > std::numeric_limits<std::uint32_t>::max() ||
      mesh.triangles.size() > std::numeric_limits<std::uint32_t>::max())
    throw_bad_input(in_file("<mesh>"), "the mesh has " + std::to_string(vertices) + " vertices and " +
                                           std::to_string(mesh.triangles.size()) +
                                           " triangles; expected fewer than 2^32 of each");
  Vec3f lo{std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
           std::numeric_limits<float>::infinity()};
  Vec3f hi = -lo;
  validate_mesh(mesh);
  for (const Vec3f& p : mesh.positions) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  if (vertices > 0) scene_->diagonal = length(to_double(hi) - to_double(lo));

  scene_->device = rtcNewDevice(nullptr);
  if (!scene_->device)
    throw_bad_input(embree_location(), std::string("creating the Embree device failed: ") +
                                           embree_error_name(rtcGetDeviceError(nullptr)));
  rtcSetDeviceErrorFunction(scene_->device, &Scene::on_error, scene_.get());
  scene_->scene = rtcNewScene(scene_->device);
  scene_->check("creating the Embree scene");
  // Robust mode makes the triangle test watertight: a ray through a shared edge of the front
  // surface must not slip through and call a hidden point visible.
  rtcSetSceneFlags(scene_->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene_->scene, RTC_BUILD_QUALITY_HIGH);

  if (!mesh.triangles.empty()) {
    RTCGeometry geometry = rtcNewGeometry(scene_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    scene_->check("creating the Embree triangle geometry");
    // Embree's own buffers (not shared ones) carry the padding its SIMD loads read past the end.
    auto* vertex_buffer = static_cast<float*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), vertices));
    auto* index_buffer = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(std::uint32_t), mesh.triangles.size()));
    if (!vertex_buffer || !index_buffer) {
      rtcReleaseGeometry(geometry);
      scene_->check("allocating Embree's geometry buffers");
      throw_bad_input(embree_location(), "allocating Embree's geometry buffers failed");
    }
    for (std::size_t i = 0; i < vertices; ++i) {
      vertex_buffer[3 * i] = mesh.positions[i].x;
      vertex_buffer[3 * i + 1] = mesh.positions[i].y;
      vertex_buffer[3 * i + 2] = mesh.positions[i].z;
    }
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
      for (std::size_t k = 0; k < 3; ++k) index_buffer[3 * t + k] = mesh.triangles[t][k];
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(scene_->scene, geometry);
    rtcReleaseGeometry(geometry);  // the scene holds its own reference
    scene_->check("building the Embree geometry");
  }
  rtcCommitScene(scene_->scene);
  scene_->check("building the Embree scene");
}

RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;

double RayCaster::diagonal() const { return scene_->diagonal; }

std::vector<std::uint8_t> RayCaster::visible(const Camera& camera, std::span<const Vec3f> points,
                                             const GroundTruthSettings& settings) const {
  validate_camera(camera);
  if (!(std::isfinite(settings.relative_tolerance) && settings.relative_tolerance >= 0))
    throw_bad_argument("ground truth: relative_tolerance = " + std::to_string(settings.relative_tolerance) +
                       "; expected a finite number >= 0");
  std::vector<std::uint8_t> visible(points.size(), 0);
  if (points.empty()) return visible;

  const detail::ProjectionMatrix projection = detail::projection_matrix(camera);
  const bool orthographic = camera.projection == Projection::orthographic;
  const Vec3d eye = eye_position(camera);
  const Vec3d forward = view_direction(camera);
  const double eps = settings.relative_tolerance * scene_->diagonal;
  RTCScene scene = scene_->scene;

  auto cast = [&](std::size_t i) -> std::uint8_t {
    std::uint32_t pixel = 0;
    float depth = 0;
    if (!detail::project_to_pixel(projection, camera.width, camera.height, points[i], pixel, depth)) return 0;
    const Vec3d p = to_double(points[i]);
    Vec3d origin, direction;
    double distance = 0;
    if (orthographic) {
      // The viewing ray of an orthographic camera runs along +z from the camera's plane.
      distance = to_camera(camera, p).z;
      origin = p - forward * distance;
      direction = forward;
    } else {
      const Vec3d to_point = p - eye;
      distance = length(to_point);
      origin = eye;
      direction = to_point * (1.0 / distance);
    }
    const double free_length = distance - eps;
    if (!(free_length > 0)) return 1;  // nothing fits between the camera and the point
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRay ray{};
    ray.org_x = static_cast<float>(origin.x);
    ray.org_y = static_cast<float>(origin.y);
    ray.org_z = static_cast<float>(origin.z);
    ray.tnear = 0;
    ray.dir_x = static_cast<float>(direction.x);
    ray.dir_y = static_cast<float>(direction.y);
    ray.dir_z = static_cast<float>(direction.z);
    ray.time = 0;
    ray.tfar = static_cast<float>(free_length);
    // Debian's Embree is built with ray masks: a ray with mask 0 hits nothing.
    ray.mask = 0xFFFFFFFFu;
    ray.id = 0;
    ray.flags = 0;
    rtcOccluded1(scene, &context, &ray);
    // Embree marks an occluded ray by setting tfar to -infinity.
    return ray.tfar == -std::numeric_limits<float>::infinity() ? 0 : 1;
  };

  // The library's one thread pool (parallel_for.h), so `threads` means what it means everywhere.
  parallel_ranges(points.size(), settings.threads, kChunk, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) visible[i] = cast(i);
  });
  scene_->check("casting rays");
  return visible;
}

std::vector<float> RayCaster::first_hits(std::span<const Vec3f> origins, std::span<const Vec3f> directions,
                                         int threads) const {
  if (origins.size() != directions.size() && origins.size() != 1)
    throw_bad_argument("first_hits: " + std::to_string(origins.size()) + " origins for " +
                       std::to_string(directions.size()) + " directions; expected one per ray or one for all");
  for (const Vec3f& o : origins)
    if (!is_finite(o)) throw_bad_argument("first_hits: a ray origin has a NaN or infinite coordinate");
  for (const Vec3f& d : directions)
    if (!is_finite(d) || !(length(d) > 0)) throw_bad_argument("first_hits: a ray direction is zero, NaN or infinite");
  std::vector<float> hits(directions.size(), std::numeric_limits<float>::infinity());
  if (directions.empty()) return hits;
  RTCScene scene = scene_->scene;
  auto cast = [&](std::size_t i) {
    const Vec3f o = origins.size() == 1 ? origins[0] : origins[i];
    const Vec3f d = directions[i];
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh{};
    rh.ray.org_x = o.x;
    rh.ray.org_y = o.y;
    rh.ray.org_z = o.z;
    rh.ray.tnear = 0;
    rh.ray.dir_x = d.x;
    rh.ray.dir_y = d.y;
    rh.ray.dir_z = d.z;
    rh.ray.time = 0;
    rh.ray.tfar = std::numeric_limits<float>::infinity();
    rh.ray.mask = 0xFFFFFFFFu;  // Debian's Embree is built with ray masks
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &context, &rh);
    // tfar is a parameter along the direction; scaled to a distance for directions not of unit length.
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) hits[i] = rh.ray.tfar * static_cast<float>(length(d));
  };
  parallel_ranges(directions.size(), threads, kChunk, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) cast(i);
  });
  scene_->check("casting rays");
  return hits;
}

std::vector<std::uint8_t> ray_cast_visibility(const Mesh& mesh, const Camera& camera, std::span<const Vec3f> points,
                                              const GroundTruthSettings& settings) {
  return RayCaster(mesh).visible(camera, points, settings);
}

}  // namespace pointvis
