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

using test::shell_quote;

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
  for (const Vec3d& eye : eyes) cameras.push_back(test::look_at(eye, {0, 0, 0.3}, 200, 200, 45));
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
  EXPECT_GT(coverage, 0.99);  // the rest: seen only within the occlusion margin of an edge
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


TEST_F(ColorizeClosedLoop, WithoutTheOcclusionMarginTheBoxBleedsOntoTheWall) {
  // Why the margin is 2 px by default: the photos' splats reach 1 px beyond the box's silhouette
  // and the bilinear sample 1 px more, so a wall point 2 px from the box's edge in the depth
  // buffer can sample red. (The window filter already hides wall points within 1 px of it.)
  const ClosedLoop& L = *loop_;
  auto red_wall_points = [&L](int margin) {
    ColorizeSettings settings;
    settings.occlusion_margin_px = margin;
    const ColorizeResult r = colorize(view(L.grey), L.cameras, L.photos, settings);
    std::size_t red = 0;
    for (std::size_t i = 0; i < L.scene.wall_count; ++i)
      red += r.coloured[i] && r.colors[i].r - L.scene.cloud.colors[i].r >= 25;
    return red;
  };
  EXPECT_GT(red_wall_points(0), 100u);
  EXPECT_EQ(red_wall_points(ColorizeSettings{}.occlusion_margin_px), 0u);
}

TEST_F(ColorizeClosedLoop, EveryViewContributes) {
  const ClosedLoop& L = *loop_;
  ASSERT_EQ(L.result.per_view.size(), L.cameras.size());
  for (const ColorizeViewStats& s : L.result.per_view) {
    EXPECT_GT(s.coloured, s.visible * 9 / 10);
    EXPECT_EQ(s.coloured + s.near_border + s.occlusion_edge, s.visible);
  }
  std::size_t samples = 0, coloured = 0;
  for (std::size_t i = 0; i < L.result.views.size(); ++i) {
    samples += L.result.views[i];
    coloured += L.result.coloured[i];
    EXPECT_EQ(L.result.coloured[i] != 0, L.result.views[i] > 0);
  }
  std::size_t per_view_total = 0;
  for (const ColorizeViewStats& s : L.result.per_view) per_view_total += s.coloured;
  EXPECT_EQ(samples, per_view_total);
  EXPECT_EQ(coloured, L.result.coloured_count);
}

TEST_F(ColorizeClosedLoop, CommandLineGivesTheLibraryResult) {
  ASSERT_FALSE(test::cli_path().empty()) << "the pointvis binary is not built";
  const std::string cli = shell_quote(test::cli_path());
  std::string output;
  const ClosedLoop& L = *loop_;
  const std::string out_path = L.dir.file("coloured.ply");
  const int rc = test::run_command(cli + " colorize " + shell_quote(L.cloud_path) + " --colmap " +
                                       shell_quote(L.model_dir) + " --images " + shell_quote(L.images_dir) + " -o " +
                                       shell_quote(out_path),
                                   &output);
  ASSERT_EQ(rc, 0) << output;
  EXPECT_NE(output.find("coloured from 4 photos"), std::string::npos) << output;
  const PointCloud out = read_point_cloud(out_path);
  ASSERT_EQ(out.size(), L.grey.size());
  EXPECT_EQ(out.colors, L.result.colors);
  EXPECT_EQ(out.normals.size(), L.grey.size());
  const ScalarAttribute* views = nullptr;
  for (const auto& a : out.extra)
    if (a.name == "views") views = &a;
  ASSERT_NE(views, nullptr) << "no 'views' property";
  EXPECT_EQ(views->type, ScalarType::uint16);
  ASSERT_EQ(views->values.size(), L.grey.size());
  for (std::size_t i = 0; i < L.grey.size(); ++i) ASSERT_EQ(views->values[i], L.result.views[i]) << "point " << i;

  // A photo of the wrong size is named.
  const std::string small_images = L.dir.file("small_images");
  fs::create_directories(small_images);
  for (int k = 1; k <= 4; ++k) {
    Image tiny;
    tiny.width = k == 3 ? 100 : 200;
    tiny.height = k == 3 ? 100 : 200;
    tiny.rgb.assign(3 * static_cast<std::size_t>(tiny.width * tiny.height), 90);
    write_png(small_images + "/view_" + std::to_string(k) + ".png", tiny);
  }
  EXPECT_EQ(test::run_command(cli + " colorize " + shell_quote(L.cloud_path) + " --colmap " + shell_quote(L.model_dir) +
                                  " --images " + shell_quote(small_images) + " -o " + shell_quote(out_path) + " -q",
                              &output),
            3)
      << output;
  EXPECT_NE(output.find("view_3.png: is 100x100 pixels; expected 200x200"), std::string::npos) << output;
  // A missing photo is an input error, or skipped with --skip-missing.
  fs::remove(small_images + "/view_3.png");
  EXPECT_EQ(test::run_command(cli + " colorize " + shell_quote(L.cloud_path) + " --colmap " + shell_quote(L.model_dir) +
                                  " --images " + shell_quote(small_images) + " -o " + shell_quote(out_path) + " -q",
                              &output),
            3)
      << output;
  EXPECT_EQ(test::run_command(cli + " colorize " + shell_quote(L.cloud_path) + " --colmap " + shell_quote(L.model_dir) +
                                  " --images " + shell_quote(small_images) + " -o " + shell_quote(out_path) +
                                  " --skip-missing",
                              &output),
            0)
      << output;
  EXPECT_NE(output.find("coloured from 3 photos"), std::string::npos) << output;
  EXPECT_NE(output.find("skipped image 3"), std::string::npos) << output;
}

// ---- the rules on tiny scenes -----------------------------------------------------------------

Image uniform_image(const Camera& c, Rgb8 color) {
  Image image;
  image.width = c.width;
  image.height = c.height;
  for (int i = 0; i < c.width * c.height; ++i) image.rgb.insert(image.rgb.end(), {color.r, color.g, color.b});
  return image;
}

Camera frontal_camera(double distance, int side = 64, double fov = 40) {
  return test::look_at({0, 0, distance}, {0, 0, 0}, side, side, fov);
}

/// A small patch in the plane z = 0 facing +z, with the centre point at index (n*n)/2.
PointCloud patch(float half, int n) { return test::grid_plane(-half, half, -half, half, 0, n, n, true); }

TEST(Colorize, SrgbCurveRoundTripsEveryLevel) {
  for (int v = 0; v < 256; ++v) EXPECT_EQ(linear_to_srgb(srgb_to_linear(static_cast<std::uint8_t>(v))), v);
  EXPECT_EQ(srgb_to_linear(0), 0.0);
  EXPECT_EQ(srgb_to_linear(255), 1.0);
  EXPECT_EQ(linear_to_srgb(-1), 0);
  EXPECT_EQ(linear_to_srgb(2), 255);
  // Linear light: the mean of black and white is far brighter than level 128.
  EXPECT_EQ(linear_to_srgb(0.5), 188);
}

TEST(Colorize, UniformPhotoGivesItsColourExactly) {
  const PointCloud cloud = patch(0.3f, 41);
  const Camera camera = frontal_camera(2);
  const Rgb8 color{37, 150, 222};
  const Image photo = uniform_image(camera, color);
  const ColorizeResult r = colorize(view(cloud), std::span(&camera, 1), std::span(&photo, 1));
  ASSERT_EQ(r.colors.size(), cloud.size());
  EXPECT_EQ(r.coloured_count, cloud.size());  // the whole patch is in view, away from the border
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_EQ(r.colors[i], color) << i;
    EXPECT_EQ(r.views[i], 1) << i;
  }
}

TEST(Colorize, NearViewOutweighsFarViewByTheSquareOfTheDistance) {
  // Both views frontal with the same lens: w = fx fy / d^2, so the view at distance 2 weighs
  // (4 / 2)^2 = 4 times the one at distance 4: 0.8 and 0.2 of the blend, in linear light.
  const PointCloud cloud = patch(0.1f, 21);
  const Camera cameras[] = {frontal_camera(2), frontal_camera(4)};
  const Image photos[] = {uniform_image(cameras[0], {255, 0, 40}), uniform_image(cameras[1], {0, 0, 200})};
  const ColorizeResult r = colorize(view(cloud), cameras, photos);
  const std::size_t centre = cloud.size() / 2;
  ASSERT_EQ(cloud.positions[centre].x, 0);
  ASSERT_EQ(cloud.positions[centre].y, 0);
  ASSERT_TRUE(r.coloured[centre]);
  EXPECT_EQ(r.views[centre], 2);
  const Rgb8 c = r.colors[centre];
  EXPECT_EQ(c.r, linear_to_srgb(0.8));
  EXPECT_EQ(c.g, 0);
  EXPECT_EQ(c.b, linear_to_srgb(0.8 * srgb_to_linear(40) + 0.2 * srgb_to_linear(200)));
}

TEST(Colorize, ObliqueViewWeighsByTheCosine) {
  // A view at 60 degrees from the normal, at the same distance and with the same lens as a
  // frontal one, weighs cos 60 = 1/2 of it: 2/3 frontal, 1/3 oblique.
  const PointCloud cloud = patch(0.05f, 11);
  const double d = 3;
  const Camera frontal = frontal_camera(d);
  const Camera oblique = test::look_at({d * std::sin(kPi / 3), 0, d * std::cos(kPi / 3)}, {0, 0, 0}, 64, 64);
  const Camera cameras[] = {frontal, oblique};
  const Image photos[] = {uniform_image(cameras[0], {255, 255, 255}), uniform_image(cameras[1], {0, 0, 0})};
  const ColorizeResult r = colorize(view(cloud), cameras, photos);
  const std::size_t centre = cloud.size() / 2;
  ASSERT_EQ(r.views[centre], 2);
  EXPECT_NEAR(r.colors[centre].r, linear_to_srgb(2.0 / 3.0), 1);
}

TEST(Colorize, UnseenPointsKeepTheirColourOrGetTheFlag) {
  PointCloud cloud = patch(0.1f, 5);
  const ColorizeResult none = colorize(view(cloud), {}, {});
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_EQ(none.colors[i], (Rgb8{255, 0, 255}));
    EXPECT_EQ(none.coloured[i], 0);
    EXPECT_EQ(none.views[i], 0);
  }
  cloud.colors.assign(cloud.size(), {1, 2, 3});
  EXPECT_EQ(colorize(view(cloud), {}, {}).colors[7], (Rgb8{1, 2, 3}));
  ColorizeSettings flag;
  flag.flag_unseen = true;
  flag.unseen_color = {0, 255, 0};
  EXPECT_EQ(colorize(view(cloud), {}, {}, flag).colors[7], (Rgb8{0, 255, 0}));
  // A point behind the camera is unseen too.
  const Camera behind = frontal_camera(-2);
  const Image photo = uniform_image(behind, {9, 9, 9});
  const ColorizeResult r = colorize(view(cloud), std::span(&behind, 1), std::span(&photo, 1));
  EXPECT_EQ(r.coloured_count, 0u);
  EXPECT_EQ(r.colors[7], (Rgb8{1, 2, 3}));
}

TEST(Colorize, PointsWithinAPixelOfTheBorderAreSkipped) {
  // A patch larger than the view: the points projecting within border_px of the edge are not
  // coloured; all the others are.
  const PointCloud cloud = patch(1.5f, 151);
  const Camera camera = frontal_camera(2, 48);
  const Image photo = uniform_image(camera, {200, 100, 50});
  const ColorizeResult r = colorize(view(cloud), std::span(&camera, 1), std::span(&photo, 1));
  ASSERT_EQ(r.per_view.size(), 1u);
  EXPECT_GT(r.per_view[0].near_border, 0u);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const ImagePoint p = project(camera, to_double(cloud.positions[i]));
    const double b = 1 + 1e-4;  // float rounding either side of the line
    const double far_in = 1 - 1e-4;
    if (p.u < far_in || p.v < far_in || p.u > camera.width - far_in || p.v > camera.height - far_in) {
      EXPECT_FALSE(r.coloured[i]) << "point " << i << " at u=" << p.u << " v=" << p.v;
    } else if (p.u > b && p.v > b && p.u < camera.width - b && p.v < camera.height - b) {
      EXPECT_TRUE(r.coloured[i]) << "point " << i << " at u=" << p.u << " v=" << p.v;
    }
  }
}

TEST(Colorize, CloudWithoutNormalsIsColouredWithEqualCosines) {
  PointCloud cloud = patch(0.1f, 21);
  cloud.normals.clear();
  const Camera cameras[] = {frontal_camera(2), frontal_camera(4)};
  const Image photos[] = {uniform_image(cameras[0], {255, 255, 255}), uniform_image(cameras[1], {0, 0, 0})};
  ColorizeSettings settings;
  settings.estimate_missing_normals = false;
  const ColorizeResult r = colorize(view(cloud), cameras, photos, settings);
  EXPECT_EQ(r.colors[cloud.size() / 2].r, linear_to_srgb(0.8));
  EXPECT_TRUE(r.warnings.empty());  // back-point removal skipped, as asked: no warning
  // By default the normals are estimated: on this frontal patch they face both cameras, so the
  // cosines are equal (1) all the same.
  const ColorizeResult estimated = colorize(view(cloud), cameras, photos);
  EXPECT_EQ(estimated.colors[cloud.size() / 2].r, linear_to_srgb(0.8));
  EXPECT_TRUE(estimated.warnings.empty());
}

TEST(Colorize, OrthographicViewColours) {
  const PointCloud cloud = patch(0.2f, 21);
  LookAt la;
  la.eye = {0, 0, 5};
  la.target = {0, 0, 0};
  la.ortho_height = 1;
  la.width = la.height = 64;
  const Camera camera = make_look_at_camera(la);
  const Image photo = uniform_image(camera, {10, 20, 30});
  const ColorizeResult r = colorize(view(cloud), std::span(&camera, 1), std::span(&photo, 1));
  EXPECT_EQ(r.coloured_count, cloud.size());
  EXPECT_EQ(r.colors[0], (Rgb8{10, 20, 30}));
}

TEST(Colorize, BadArgumentsAreNamed) {
  const PointCloud cloud = patch(0.1f, 5);
  const Camera cameras[] = {frontal_camera(2), frontal_camera(3)};
  Image photos[] = {uniform_image(cameras[0], {0, 0, 0}), uniform_image(cameras[1], {0, 0, 0})};
  photos[1].width = 32;
  try {
    colorize(view(cloud), cameras, photos);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_argument);
    EXPECT_NE(e.message().find("view 1: the image is 32x64 pixels; expected its camera's 64x64"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(colorize(view(cloud), cameras, std::span(photos, 1)), Error);
  ColorizeSettings bad;
  bad.occlusion_margin_px = -1;
  EXPECT_THROW(colorize(view(cloud), {}, {}, bad), Error);
  bad = {};
  bad.border_px = 0.2;
  EXPECT_THROW(colorize(view(cloud), {}, {}, bad), Error);
  ColorAccumulator wrong_size = make_color_accumulator(3);
  EXPECT_THROW(add_view_colors(wrong_size, view(cloud), cameras[0], photos[0]), Error);
  EXPECT_THROW(finish_colors(wrong_size, view(cloud)), Error);
}

TEST(Colorize, ProgressIsCalledOncePerView) {
  const PointCloud cloud = patch(0.1f, 11);
  const Camera cameras[] = {frontal_camera(2), frontal_camera(3), frontal_camera(4)};
  const Image photos[] = {uniform_image(cameras[0], {0, 0, 0}), uniform_image(cameras[1], {0, 0, 0}),
                          uniform_image(cameras[2], {0, 0, 0})};
  std::vector<std::size_t> seen;
  colorize(view(cloud), cameras, photos, {}, [&seen](std::size_t v, std::size_t views, const ColorizeViewStats& s) {
    EXPECT_EQ(views, 3u);
    EXPECT_GT(s.coloured, 0u);
    seen.push_back(v);
  });
  EXPECT_EQ(seen, (std::vector<std::size_t>{0, 1, 2}));
}

// Issue 10, item 11: an image name from a model never opens a file outside the photo folder unless
// the caller allows it.
TEST(ColorizeColmap, ImageNamesLeavingThePhotoFolderAreRefusedUnlessAllowed) {
  test::TempDir dir;
  const PointCloud cloud = patch(0.2f, 21);
  const Camera camera = frontal_camera(2, 32);
  fs::create_directories(dir.file("model"));
  fs::create_directories(dir.file("photos"));
  write_png(dir.file("outside.png"), uniform_image(camera, {10, 200, 30}));
  test::write_text(dir.file("model/cameras.txt"), "1 PINHOLE 32 32 " + std::to_string(camera.fx) + " " +
                                                      std::to_string(camera.fy) + " 16 16\n");
  // world_to_camera of the frontal camera: the eye at +2 on z looking down -z is a half turn about y.
  const auto write_images = [&](const std::string& name) {
    test::write_text(dir.file("model/images.txt"), "7 0 0 1 0 0 0 2 1 " + name + "\n\n");
  };
  fs::create_directories(dir.file("photos/a"));
  for (const std::string& name : {std::string("../outside.png"), dir.file("outside.png"), std::string("a/../../outside.png")}) {
    SCOPED_TRACE(name);
    write_images(name);
    const Error e = test::expect_error(ErrorKind::bad_input, [&] {
      colorize_colmap(view(cloud), dir.file("model"), dir.file("photos"));
    });
    EXPECT_NE(std::string(e.what()).find("images.txt: image 7"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("leads outside the photo folder"), std::string::npos) << e.what();
    ColmapPhotoSettings allow;
    allow.allow_outside_folder = true;
    const ColmapColorizeResult r = colorize_colmap(view(cloud), dir.file("model"), dir.file("photos"), {}, allow);
    EXPECT_EQ(r.photos_used, 1u);
    EXPECT_EQ(r.colors.colors[cloud.size() / 2], (Rgb8{10, 200, 30}));
  }
  // Inside the folder, "a/../" is fine.
  fs::copy_file(dir.file("outside.png"), dir.file("photos/inside.png"));
  write_images("a/../inside.png");
  EXPECT_EQ(colorize_colmap(view(cloud), dir.file("model"), dir.file("photos")).photos_used, 1u);
}

}  // namespace
}  // namespace pointvis
