// Stage 1, back points (paper section 2.4).
#include <string>

#include "pointvis/error.h"
#include "pointvis/visibility.h"

namespace pointvis {

std::size_t remove_back_points(const Camera& camera, std::span<const Vec3f> positions,
                               std::span<const Vec3f> normals, std::span<std::uint8_t> visible) {
  if (normals.size() != positions.size() || visible.size() != positions.size())
    throw_bad_argument("remove_back_points: " + std::to_string(positions.size()) + " positions, " +
                       std::to_string(normals.size()) + " normals and " + std::to_string(visible.size()) +
                       " mask entries; expected one of each per point");
  const TowardsCamera towards = towards_camera(camera);
  std::size_t removed = 0;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    // V points from the point to the eye, so V . N < 0 means the normal faces away (the paper's sign).
    const Vec3f v = towards(positions[i]);
    const bool back = dot(v, normals[i]) < 0;
    removed += back & (visible[i] != 0);
    visible[i] = back ? 0 : visible[i];
  }
  return removed;
}

}  // namespace pointvis
