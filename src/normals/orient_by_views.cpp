// Orienting consistently oriented pieces by what cameras see (normals.h, orient_pieces_toward_views).
#include <algorithm>

#include "normals/normal_field.h"
#include "pointvis/error.h"
#include "pointvis/normals.h"
#include "pointvis/visibility.h"
#include "visibility/surface_rule.h"

namespace pointvis {

namespace detail {

void add_view_votes(const Camera& camera, const PointsView& points, const VisibilitySettings& settings,
                    std::span<const Vec3f> normals, std::span<const std::uint32_t> piece, std::span<std::uint8_t> seen,
                    VisibilityScratch& scratch, std::span<std::int64_t> votes) {
  compute_visible_mask(camera, points, settings, seen, scratch);
  const TowardsCamera towards = towards_camera(camera);
  for (std::size_t i = 0; i < points.positions.size(); ++i)
    if (seen[i]) {
      const float facing = dot(normals[i], towards(points.positions[i]));
      votes[piece[i]] += facing > 0 ? 1 : (facing < 0 ? -1 : 0);
    }
}

}  // namespace detail

std::size_t orient_pieces_toward_views(std::span<const Vec3f> positions, std::span<Vec3f> normals,
                                       std::span<const std::uint32_t> piece, std::span<const Camera> cameras,
                                       std::size_t max_views) {
  if (normals.size() != positions.size() || piece.size() != positions.size())
    throw_bad_argument("orient_pieces_toward_views: " + std::to_string(positions.size()) + " positions, " +
                       std::to_string(normals.size()) + " normals and " + std::to_string(piece.size()) +
                       " piece ids; expected one of each per point");
  if (positions.empty() || cameras.empty()) return 0;
  std::uint32_t pieces = 0;
  for (std::uint32_t p : piece) pieces = std::max(pieces, p + 1);
  std::vector<std::int64_t> votes(pieces, 0);
  // The seen surface without back-point removal (their sign is what is in question): surface
  // mode's splats close the gaps between sparse front points, through which points of the far
  // side would otherwise win pixels and vote the wrong way.
  VisibilitySettings s;
  s.mode = VisibilityMode::surface;
  s.stages.back_points = false;
  s.point_spacing = spacing_for(s, positions);
  VisibilityScratch scratch;
  std::vector<std::uint8_t> seen(positions.size());
  const PointsView points{positions, {}, {}};
  const std::size_t stride = max_views == 0 ? 1 : std::max<std::size_t>(1, cameras.size() / max_views);
  for (std::size_t k = 0; k < cameras.size(); k += stride) {
    detail::add_view_votes(cameras[k], points, s, normals, piece, seen, scratch, votes);
  }
  std::size_t flipped = 0;
  for (std::size_t i = 0; i < positions.size(); ++i)
    if (votes[piece[i]] < 0) {
      normals[i] = -normals[i];
      ++flipped;
    }
  return flipped;
}

}  // namespace pointvis
