// Inserted points (paper section 2.6 and Figure 5): a pixel whose point the window filter hid
// gets a point on the front surface around it, with the paper's four-neighbour normal.
#include <array>
#include <cmath>
#include <limits>

#include "pointvis/error.h"
#include "mask_rules.h"
#include "window_extrema.h"

namespace pointvis {

Vec3f four_neighbour_normal(Vec3f p, Vec3f upper_left, Vec3f upper_right, Vec3f lower_right, Vec3f lower_left) {
  const std::array<Vec3f, 4> u = {normalize(upper_left - p), normalize(upper_right - p), normalize(lower_right - p),
                                  normalize(lower_left - p)};
  Vec3f n{};
  for (std::size_t i = 0; i < 4; ++i) n = n + cross(u[i], u[(i + 1) % 4]);
  return n * 0.25f;
}

namespace {

// Quadrant of an image offset, in the cyclic order four_neighbour_normal wants: 0 upper-left,
// 1 upper-right, 2 lower-right, 3 lower-left. The half-open bounds partition every offset but
// (0, 0) into four quarter-turns of one another.
int quadrant(int dx, int dy) {
  if (dx <= 0 && dy < 0) return 0;
  if (dx > 0 && dy <= 0) return 1;
  if (dx >= 0 && dy > 0) return 2;
  return 3;
}

}  // namespace

Vec3f inserted_point_position(const Camera& camera, int x, int y, double depth) {
  return to_float(unproject(camera, x + 0.5, y + 0.5, depth));
}

void check_fill_settings(const FillSettings& fill) {
  if (fill.search_radius < 1 || fill.search_radius > 64)
    throw_bad_argument("fill search radius " + std::to_string(fill.search_radius) + " is out of range; expected 1..64");
}

InsertedPoints fill_gaps(const Camera& camera, const DepthBuffer& b, std::span<const std::uint8_t> hidden,
                         const PointsView& points, const WindowFilterSettings& window, const FillSettings& fill) {
  if (hidden.size() != b.depth.size()) throw_bad_argument("fill_gaps: hidden-pixel mask does not match the depth buffer");
  check_fill_settings(fill);
  const int w = b.width, h = b.height, r = window.radius;
  const WindowExtrema e = window_extrema(b, r, false);
  const TowardsCamera towards = towards_camera(camera);
  InsertedPoints out;
  auto index = [w](int x, int y) { return static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x); };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t p = index(x, y);
      if (!hidden[p]) continue;
      const float meandep = 0.5f * (e.max[p] + e.min[p]);
      // Depth and colour: the mean over the window's front points, those nearer than meandep.
      double depth_sum = 0, cr = 0, cg = 0, cb = 0;
      int front = 0;
      for (int yy = std::max(0, y - r); yy <= std::min(h - 1, y + r); ++yy)
        for (int xx = std::max(0, x - r); xx <= std::min(w - 1, x + r); ++xx) {
          const std::size_t q = index(xx, yy);
          if (hidden[q] || b.point[q] == kNoPoint || !(b.depth[q] < meandep)) continue;
          depth_sum += b.depth[q];
          if (points.has_colors()) {
            const Rgb8 c = points.colors[b.point[q]];
            cr += c.r;
            cg += c.g;
            cb += c.b;
          }
          ++front;
        }
      if (front == 0) continue;  // only possible when the window's front pixels are hidden too
      const double depth = depth_sum / front;
      const Vec3f pos = inserted_point_position(camera, x, y, depth);
      // The four quadrant neighbours: nearest front point (in 3D, as the paper asks) per quadrant
      // within the search radius; "front" = nearer than this pixel's meandep and not hidden.
      std::array<std::uint32_t, 4> nearest;
      nearest.fill(kNoPoint);
      std::array<float, 4> best;
      best.fill(std::numeric_limits<float>::infinity());
      Vec3f normal_sum{};
      const int R = fill.search_radius;
      for (int yy = std::max(0, y - R); yy <= std::min(h - 1, y + R); ++yy)
        for (int xx = std::max(0, x - R); xx <= std::min(w - 1, x + R); ++xx) {
          if (xx == x && yy == y) continue;
          const std::size_t q = index(xx, yy);
          const std::uint32_t i = b.point[q];
          if (i == kNoPoint || hidden[q] || !(b.depth[q] < meandep)) continue;
          const Vec3f d = points.positions[i] - pos;
          const float dist2 = dot(d, d);
          const int k = quadrant(xx - x, yy - y);
          if (dist2 < best[static_cast<std::size_t>(k)]) {
            best[static_cast<std::size_t>(k)] = dist2;
            nearest[static_cast<std::size_t>(k)] = i;
          }
          if (points.has_normals() && std::abs(xx - x) <= r && std::abs(yy - y) <= r)
            normal_sum = normal_sum + normalize(points.normals[i]);
        }
      Vec3f n{};
      if (nearest[0] != kNoPoint && nearest[1] != kNoPoint && nearest[2] != kNoPoint && nearest[3] != kNoPoint)
        n = four_neighbour_normal(pos, points.positions[nearest[0]], points.positions[nearest[1]],
                                  points.positions[nearest[2]], points.positions[nearest[3]]);
      if (!(length(n) > 1e-6f)) n = normal_sum;
      const Vec3f to_eye = towards(pos);
      if (!(length(n) > 1e-6f)) n = to_eye;
      n = normalize(n);
      if (dot(n, to_eye) < 0) n = -n;  // the cross products' sign depends on the image's handedness
      out.positions.push_back(pos);
      out.normals.push_back(n);
      if (points.has_colors())
        out.colors.push_back({static_cast<std::uint8_t>(std::lround(cr / front)),
                              static_cast<std::uint8_t>(std::lround(cg / front)),
                              static_cast<std::uint8_t>(std::lround(cb / front))});
      out.pixel.push_back(static_cast<std::uint32_t>(p));
      out.replaces.push_back(b.point[p]);
    }
  return out;
}

}  // namespace pointvis
