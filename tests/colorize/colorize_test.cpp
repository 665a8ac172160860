// Colouring from photos (include/pointvis/colorize.h).
//
// ColorizeClosedLoop: a coloured synthetic scene (a red box in front of a blue-green textured
// wall) photographed with the project's own renderer from four known cameras; the photos go to
// PNG and the cameras to a COLMAP text model, both read back through the loaders, and a grey copy
// of the cloud is coloured from them. Ground truth comes from geometry: a wall point is occluded
// from a camera when the segment to the eye crosses the box.
// Colorize: the blend, the weight, the unseen rule and the argument checks on tiny scenes whose
// answers follow from the rules in the header.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "pointvis/colmap.h"
#include "pointvis/colorize.h"
#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/render.h"
#include "test_support.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;

constexpr Rgb8 kGrey{128, 128, 128};
constexpr double kPi = 3.14159265358979323846;

std::uint8_t to_level(double v) { return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L)); }

// ---- the scene --------------------------------------------------------------------------------
// Wall: z = 0, [-1, 1]^2, normal +z, 251 x 251 points (spacing 0.008 world units, about 0.6 px in
// every photo below). Its colour varies smoothly with position: at most about 300 levels per
// world unit in any channel, about 4 levels per pixel at these cameras' 0.013-unit footprint.
Rgb8 wall_color(Vec3f p) {
  return {to_level(30 + 25 * std::sin(2 * kPi * p.x / 0.6)),
          to_level(95 + 35 * (p.x + 1) + 30 * std::sin(2 * kPi * p.y / 0.7)),
          to_level(110 + 50 * (p.y + 1))};
}

// Box: [-0.35, 0.35]^2 x [0.35, 0.85], outward normals, red with a gradient (r >= 190 everywhere,
// while the wall's r stays below 60).
constexpr float kBoxHalf = 0.35f, kBoxNear = 0.85f, kBoxFar = 0.35f;
Rgb8 box_color(Vec3f p) {
  return {to_level(190 + 60 * (p.y + kBoxHalf) / (2 * kBoxHalf)), to_level(15 + 50 * (p.x + kBoxHalf) / (2 * kBoxHalf)),
          to_level(20 + 40 * (p.z - kBoxFar) / (kBoxNear - kBoxFar))};
}

/// Points on a rectangle spanned from `origin` by `a` and `b`, `na` x `nb` of them, normal `n`.
void add_face(PointCloud& c, Vec3f origin, Vec3f a, Vec3f b, int na, int nb, Vec3f n) {
  for (int j = 0; j < nb; ++j)
    for (int i = 0; i < na; ++i) {
      const float s = static_cast<float>(i) / static_cast<float>(na - 1);
      const float t = static_cast<float>(j) / static_cast<float>(nb - 1);
      c.positions.push_back(origin + a * s + b * t);
      c.normals.push_back(n);
    }
}

struct Scene {
  PointCloud cloud;           ///< true colours
  std::size_t wall_count = 0; ///< points [0, wall_count) are the wall, the rest the box
};

Scene make_scene() {
  Scene s;
  s.cloud = test::grid_plane(-1, 1, -1, 1, 0, 251, 251, true);
  s.wall_count = s.cloud.size();
  const float h = kBoxHalf, w = 2 * kBoxHalf, d = kBoxNear - kBoxFar;
  const int n = 89, nd = 63;  // about 0.008 apart
  PointCloud& c = s.cloud;
  add_face(c, {-h, -h, kBoxNear}, {w, 0, 0}, {0, w, 0}, n, n, {0, 0, 1});
  add_face(c, {-h, -h, kBoxFar}, {w, 0, 0}, {0, w, 0}, n, n, {0, 0, -1});
  add_face(c, {-h, -h, kBoxFar}, {0, w, 0}, {0, 0, d}, n, nd, {-1, 0, 0});
  add_face(c, {h, -h, kBoxFar}, {0, w, 0}, {0, 0, d}, n, nd, {1, 0, 0});
  add_face(c, {-h, -h, kBoxFar}, {w, 0, 0}, {0, 0, d}, n, nd, {0, -1, 0});
  add_face(c, {-h, h, kBoxFar}, {w, 0, 0}, {0, 0, d}, n, nd, {0, 1, 0});
  for (std::size_t i = 0; i < c.size(); ++i)
    c.colors.push_back(i < s.wall_count ? wall_color(c.positions[i]) : box_color(c.positions[i]));
  return s;
}

std::vector<Camera> scene_cameras() {
  const Vec3d eyes[] = {{0.2, 0.1, 3.4}, {1.6, 0.5, 3.0}, {-1.5, -0.6, 3.1}, {0.4, 1.7, 2.9}};
  std::vector<Camera> cameras;
  for (const Vec3d& eye : eyes) {
    LookAt la;
    la.eye = eye;
    la.target = {0, 0, 0.3};
    la.fov_y_deg = 45;
    la.width = 200;
    la.height = 200;
    cameras.push_back(make_look_at_camera(la));
  }
  return cameras;
}

/// Does the segment from p to q cross the box grown by `grow` on every side? (Slab test.)
bool segment_hits_box(Vec3d p, Vec3d q, double grow) {
  const double lo[3] = {-kBoxHalf - grow, -kBoxHalf - grow, kBoxFar - grow};
  const double hi[3] = {kBoxHalf + grow, kBoxHalf + grow, kBoxNear + grow};
  const double a[3] = {p.x, p.y, p.z}, d[3] = {q.x - p.x, q.y - p.y, q.z - p.z};
  double t0 = 0, t1 = 1;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (a[k] < lo[k] || a[k] > hi[k]) return false;
      continue;
    }
    double ta = (lo[k] - a[k]) / d[k], tb = (hi[k] - a[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

/// Geometric truth for one point and camera, with a margin so that points near a silhouette are
/// neither: `clearly_visible` (in the image at least 3 px from its border, facing the camera at
/// less than 75 degrees, since a face seen more obliquely is a sliver a few pixels thin whose every
/// point is within the occlusion margin of an edge, and for a wall point the segment to the eye
/// misses the box grown by 0.03, about 2 px) and
/// `clearly_occluded` (a wall point whose segment crosses the box shrunk by 0.03).
struct Truth {
  bool clearly_visible = false;
  bool clearly_occluded = false;
};
Truth truth_of(const Scene& s, std::size_t i, const Camera& c) {
  const Vec3d p = to_double(s.cloud.positions[i]);
  const Vec3d eye = eye_position(c);
  Truth t;
  if (i < s.wall_count && segment_hits_box(p, eye, -0.03)) t.clearly_occluded = true;
  const ImagePoint ip = project(c, p);
  const bool in_image = ip.depth > 0 && ip.u >= 3 && ip.v >= 3 && ip.u <= c.width - 3 && ip.v <= c.height - 3;
  const bool facing = dot(normalize(to_double(s.cloud.normals[i])), normalize(eye - p)) > std::cos(75 * kPi / 180);
  const bool unblocked = i >= s.wall_count || !segment_hits_box(p, eye, 0.03);
  t.clearly_visible = in_image && facing && unblocked;
  return t;
}

// ---- COLMAP text model of the cameras ---------------------------------------------------------

/// Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method: the largest of the four
/// diagonal combinations first, for accuracy).
std::array<double, 4> quaternion_of(const std::array<double, 16>& m) {
  const double r00 = m[0], r01 = m[1], r02 = m[2], r10 = m[4], r11 = m[5], r12 = m[6], r20 = m[8], r21 = m[9],
               r22 = m[10];
  const double trace = r00 + r11 + r22;
  if (trace > 0) {
    const double s = 2 * std::sqrt(trace + 1);
    return {0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s};
  }
  if (r00 > r11 && r00 > r22) {
    const double s = 2 * std::sqrt(1 + r00 - r11 - r22);
    return {(r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s};
  }
  if (r11 > r22) {
    const double s = 2 * std::sqrt(1 + r11 - r00 - r22);
    return {(r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s};
  }
  const double s = 2 * std::sqrt(1 + r22 - r00 - r11);
  return {(r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s};
}

std::string number(double v) {
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

/// cameras.txt with one PINHOLE camera per view (ids 1..N) and images.txt naming view_K.png.
void write_colmap_model(const std::string& dir, const std::vector<Camera>& cameras) {
  fs::create_directories(dir);
  std::string cams = "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n";
  std::string imgs = "# Image list with two lines of data per image:\n";
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    const Camera& c = cameras[k];
    const std::string id = std::to_string(k + 1);
    cams += id + " PINHOLE " + std::to_string(c.width) + " " + std::to_string(c.height) + " " + number(c.fx) + " " +
            number(c.fy) + " " + number(c.cx) + " " + number(c.cy) + "\n";
    const auto q = quaternion_of(c.world_to_camera);
    const auto& m = c.world_to_camera;
    imgs += id + " " + number(q[0]) + " " + number(q[1]) + " " + number(q[2]) + " " + number(q[3]) + " " +
            number(m[3]) + " " + number(m[7]) + " " + number(m[11]) + " " + id + " view_" + id + ".png\n\n";
  }
  test::write_text(dir + "/cameras.txt", cams);
  test::write_text(dir + "/images.txt", imgs);
}

// ---- the closed loop --------------------------------------------------------------------------

/// Everything the closed-loop tests share, built once: the scene, its photos on disk, the
/// COLMAP model, and the colouring of the grey copy through the loaders.
struct ClosedLoop {
  test::TempDir dir;
  Scene scene;
  std::vector<Camera> cameras;  ///< as read back from the COLMAP model
  PointCloud grey;
  std::vector<Image> photos;    ///< as read back from PNG
  ColorizeResult result;
  std::string cloud_path, model_dir, images_dir;
};

class ColorizeClosedLoop : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    loop_ = std::make_unique<ClosedLoop>();
    ClosedLoop& L = *loop_;
    L.scene = make_scene();
    const std::vector<Camera> truth_cameras = scene_cameras();
    L.images_dir = L.dir.file("images");
    L.model_dir = L.dir.file("project");
    fs::create_directories(L.images_dir);
    RenderSettings photo;
    photo.shading = false;  // the photo shows the true colours
    photo.splat_size = 3;   // covers the gaps between points (spacing about 0.6 px)
    for (std::size_t k = 0; k < truth_cameras.size(); ++k)
      write_png(L.images_dir + "/view_" + std::to_string(k + 1) + ".png",
                render_points(truth_cameras[k], view(L.scene.cloud), {}, photo));
    write_colmap_model(L.model_dir + "/sparse/0", truth_cameras);

    // Through the loaders, as the CLI does it.
    const ColmapModel model = read_colmap_text(L.model_dir);
    for (const ColmapImage& entry : model.images) {
      L.cameras.push_back(entry.camera);
      L.photos.push_back(read_image(L.images_dir + "/" + entry.name));
    }
    L.grey = L.scene.cloud;
    std::fill(L.grey.colors.begin(), L.grey.colors.end(), kGrey);
    L.cloud_path = L.dir.file("grey.ply");
    write_ply(L.cloud_path, L.grey);
    L.result = colorize(view(L.grey), L.cameras, L.photos);

    // Round trip of the poses through quaternions and text.
    ASSERT_EQ(L.cameras.size(), truth_cameras.size());
    for (std::size_t k = 0; k < truth_cameras.size(); ++k)
      for (int e = 0; e < 16; ++e)
        ASSERT_NEAR(L.cameras[k].world_to_camera[e], truth_cameras[k].world_to_camera[e], 1e-12);
  }
  static void TearDownTestSuite() { loop_.reset(); }
  static std::unique_ptr<ClosedLoop> loop_;
};
std::unique_ptr<ClosedLoop> ColorizeClosedLoop::loop_;

int max_channel_error(Rgb8 a, Rgb8 b) {
  return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)});
}

TEST_F(ColorizeClosedLoop, VisiblePointsGetTheirTrueColour) {
  const ClosedLoop& L = *loop_;
  const std::size_t n = L.scene.cloud.size();
  std::size_t visible = 0, coloured = 0, within_20 = 0;
  double abs_error_sum = 0;
  int worst = 0;
  for (std::size_t i = 0; i < n; ++i) {
    bool seen = false;
    for (const Camera& c : L.cameras) seen = seen || truth_of(L.scene, i, c).clearly_visible;
    if (!seen) continue;
    ++visible;
    if (!L.result.coloured[i]) continue;
    ++coloured;
    const Rgb8 got = L.result.colors[i], want = L.scene.cloud.colors[i];
    abs_error_sum += std::abs(got.r - want.r) + std::abs(got.g - want.g) + std::abs(got.b - want.b);
    const int e = max_channel_error(got, want);
    worst = std::max(worst, e);
    within_20 += e <= 20;
  }
  const double coverage = static_cast<double>(coloured) / static_cast<double>(visible);
  const double mean_abs = abs_error_sum / (3.0 * static_cast<double>(coloured));
  const double fraction_within_20 = static_cast<double>(within_20) / static_cast<double>(coloured);
  std::printf("closed loop: %zu clearly visible points, %zu coloured (%.2f %%); mean abs error %.2f levels per "
              "channel; %.3f %% within 20 levels; worst %d\n",
              visible, coloured, 100 * coverage, mean_abs, 100 * fraction_within_20, worst);
  RecordProperty("mean_abs_error_levels", std::to_string(mean_abs));
  RecordProperty("fraction_within_20_levels", std::to_string(fraction_within_20));
  // The photos were drawn from the same points, so errors come only from where the photo's pixel
  // shows a neighbour (the nearest in depth of the 3x3 splats covering it, up to 1.5 px away) and
  // from the bilinear reach (1 px): a few levels at about 4 levels per pixel of texture.
  EXPECT_GT(visible, 50000u);
  EXPECT_GT(coverage, 0.97);  // the rest: seen only within the occlusion margin of an edge
  EXPECT_LT(mean_abs, 6.0);
  EXPECT_GT(fraction_within_20, 0.99);
}

TEST_F(ColorizeClosedLoop, WallBehindTheBoxIsNeverRed) {
  const ClosedLoop& L = *loop_;
  std::size_t hidden_everywhere = 0, mixed = 0, mixed_coloured = 0, naive_red = 0;
  int worst_red_excess = -255;
  for (std::size_t i = 0; i < L.scene.wall_count; ++i) {
    bool visible_somewhere = false, occluded_everywhere = true, occluded_somewhere = false;
    for (const Camera& c : L.cameras) {
      const Truth t = truth_of(L.scene, i, c);
      visible_somewhere = visible_somewhere || t.clearly_visible;
      occluded_everywhere = occluded_everywhere && t.clearly_occluded;
      occluded_somewhere = occluded_somewhere || t.clearly_occluded;
    }
    const Rgb8 got = L.result.colors[i], want = L.scene.cloud.colors[i];
    // Any coloured wall point: its red is its own (wall r < 60, box r >= 190).
    if (L.result.coloured[i]) worst_red_excess = std::max(worst_red_excess, got.r - want.r);
    if (occluded_everywhere) {
      ++hidden_everywhere;
      EXPECT_FALSE(L.result.coloured[i]) << "wall point " << i << " is behind the box from every camera";
      EXPECT_EQ(got, kGrey) << "wall point " << i;
      EXPECT_EQ(L.result.views[i], 0) << "wall point " << i;
      // What colouring without visibility would do: the first photo shows the box there.
      const long long pixel = pixel_of(L.cameras[0], to_double(L.scene.cloud.positions[i]));
      if (pixel >= 0 && L.photos[0].rgb[3 * static_cast<std::size_t>(pixel)] >= 190) ++naive_red;
    }
    if (visible_somewhere && occluded_somewhere) {
      ++mixed;
      if (L.result.coloured[i]) {
        ++mixed_coloured;
        EXPECT_LE(max_channel_error(got, want), 30) << "wall point " << i << " seen by some views, hidden in others";
      }
    }
  }
  std::printf("closed loop: %zu wall points behind the box from every camera; %zu seen by some and hidden from others "
              "(%zu coloured); worst red excess on the wall %d levels\n",
              hidden_everywhere, mixed, mixed_coloured, worst_red_excess);
  EXPECT_GT(hidden_everywhere, 1000u);
  // The scene can catch the failure: a lookup that ignores occlusion paints these points red.
  EXPECT_EQ(naive_red, hidden_everywhere);
  EXPECT_GT(mixed, 5000u);
  EXPECT_GT(mixed_coloured, mixed * 9 / 10);
  EXPECT_LT(worst_red_excess, 25);
}


TEST_F(ColorizeClosedLoop, Diag) {
  const ClosedLoop& L = *loop_;
  std::vector<VisibilityResult> vis;
  for (const Camera& c : L.cameras) vis.push_back(compute_visibility(c, view(L.grey), ColorizeSettings{}.visibility));
  std::size_t wall = 0, box = 0, novis = 0, faces[6] = {0,0,0,0,0,0};
  for (std::size_t i = 0; i < L.scene.cloud.size(); ++i) {
    bool seen = false, vis_where_seen = false;
    for (std::size_t k = 0; k < L.cameras.size(); ++k) if (truth_of(L.scene, i, L.cameras[k]).clearly_visible) { seen = true; vis_where_seen = vis_where_seen || vis[k].visible[i]; }
    if (!seen || L.result.coloured[i]) continue;
    if (!vis_where_seen) ++novis;
    if (i < L.scene.wall_count) ++wall; else { ++box; Vec3f n = L.scene.cloud.normals[i]; int f = n.z>0.5?0:n.z<-0.5?1:n.x<-0.5?2:n.x>0.5?3:n.y<-0.5?4:5; faces[f]++; }
  }
  std::printf("uncoloured clearly visible: wall %zu box %zu (faces %zu %zu %zu %zu %zu %zu); not visible per compute_visibility %zu\n", wall, box, faces[0], faces[1], faces[2], faces[3], faces[4], faces[5], novis);
  for (auto& s : L.result.per_view) std::printf("view: visible %zu coloured %zu border %zu edge %zu\n", s.visible, s.coloured, s.near_border, s.occlusion_edge);
  for (int m : {0, 1, 2, 3}) {
    ColorizeSettings cs; cs.occlusion_margin_px = m;
    auto r = colorize(view(L.grey), L.cameras, L.photos, cs);
    std::size_t red = 0, reddish = 0; int worst = 0;
    for (std::size_t i = 0; i < L.scene.wall_count; ++i) if (r.coloured[i]) { int e = r.colors[i].r - L.scene.cloud.colors[i].r; worst = std::max(worst, e); red += e >= 25; reddish += e >= 10; }
    std::printf("margin %d: wall points with red excess >= 25: %zu, >= 10: %zu, worst %d, coloured %zu\n", m, red, reddish, worst, r.coloured_count);
  }
  for (auto& v : vis) std::printf("stats: in %zu outside %zu back %zu depth %zu window %zu surface_added %zu visible %zu\n", v.stats.points_in, v.stats.outside_view, v.stats.back_points, v.stats.depth_hidden, v.stats.window_hidden, v.stats.surface_added, v.stats.visible);
}
}  // namespace
}  // namespace pointvis
