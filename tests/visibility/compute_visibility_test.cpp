#include "pointvis/visibility.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "pointvis/error.h"
#include "eval/random.h"
#include "scenes.h"
#include "test_support.h"

namespace pointvis {
namespace {

std::size_t count(const std::vector<std::uint8_t>& v) {
  std::size_t n = 0;
  for (auto x : v) n += x;
  return n;
}

Camera sphere_camera() { return test::look_at({0, 0, 4}, {0, 0, 0}, 256, 256); }

TEST(ComputeVisibility, StageCountsAddUpToTheInput) {
  PointCloud s = test::random_sphere({0, 0, 0}, 1, 30000, 3);
  PointCloud far = test::random_sphere({3, 0, -2}, 1, 5000, 4);  // partly off screen
  PointCloud all = test::concat(s, far);
  VisibilityResult r = compute_visibility(sphere_camera(), view(all), test::pixel_mode());
  const auto& st = r.stats;
  EXPECT_EQ(st.points_in, all.size());
  EXPECT_GT(st.outside_view, 0u);
  EXPECT_GT(st.back_points, 0u);
  EXPECT_GT(st.depth_hidden, 0u);
  EXPECT_EQ(st.points_in, st.outside_view + st.back_points + st.depth_hidden + st.window_hidden + st.visible);
  EXPECT_EQ(st.visible, count(r.visible));
  EXPECT_EQ(st.window_hidden, count(r.window_hidden));
  EXPECT_TRUE(r.warnings.empty());
}

TEST(ComputeVisibility, PixelModeKeepsAtMostOnePointPerPixel) {
  PointCloud s = test::random_sphere({0, 0, 0}, 1, 200000, 5);
  Camera c = sphere_camera();
  VisibilityResult r = compute_visibility(c, view(s), test::pixel_mode());
  std::vector<int> per_pixel(static_cast<std::size_t>(c.width * c.height), 0);
  for (std::size_t i = 0; i < s.size(); ++i)
    if (r.visible[i]) ++per_pixel[static_cast<std::size_t>(pixel_of(c, to_double(s.positions[i])))];
  for (int k : per_pixel) EXPECT_LE(k, 1);
}

TEST(ComputeVisibility, SurfaceModeSeesTheWholeFrontOfASphereAndNothingBehind) {
  // 200k points on a unit sphere seen from 4 units on a 256^2 image: about 5 points per covered
  // pixel, so pixel mode keeps a fraction of the front while surface mode should keep it all.
  PointCloud s = test::random_sphere({0, 0, 0}, 1, 200000, 6);
  Camera c = sphere_camera();
  VisibilitySettings settings;
  settings.mode = VisibilityMode::surface;
  VisibilityResult r = compute_visibility(c, view(s), settings);
  const Vec3f eye{0, 0, 4};
  std::size_t front = 0, front_seen = 0, back_seen = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3f v = normalize(eye - s.positions[i]);
    const float cosine = dot(v, s.normals[i]);
    if (cosine > 0.3f) {
      ++front;
      front_seen += r.visible[i];
    }
    if (cosine < 0) back_seen += r.visible[i];
  }
  EXPECT_EQ(back_seen, 0u);
  EXPECT_GT(static_cast<double>(front_seen), 0.99 * static_cast<double>(front));
  VisibilityResult pixel = compute_visibility(c, view(s), test::pixel_mode());
  EXPECT_LT(pixel.stats.visible * 2, r.stats.visible);
}

TEST(ComputeVisibility, SurfaceModeHidesADensePlaneBehindAnother) {
  Camera c = test::frontal_camera(64);
  PointCloud cloud;
  // Four points per pixel on each plane (quarter-pixel offsets), front at depth 4, back at 6.
  for (double depth : {4.0, 6.0})
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width; ++x)
        for (int k = 0; k < 4; ++k) {
          Vec3d p = unproject(c, x + 0.25 + 0.5 * (k % 2), y + 0.25 + 0.5 * (k / 2), depth);
          cloud.positions.push_back(to_float(p));
          cloud.normals.push_back({0, 0, 1});
        }
  VisibilitySettings settings;
  settings.mode = VisibilityMode::surface;
  VisibilityResult r = compute_visibility(c, view(cloud), settings);
  const std::size_t half = cloud.size() / 2;
  std::size_t front_seen = 0, back_seen = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) (i < half ? front_seen : back_seen) += r.visible[i];
  EXPECT_EQ(front_seen, half);
  EXPECT_EQ(back_seen, 0u);
}

TEST(ComputeVisibility, GapModesAndStages) {
  Camera c = test::frontal_camera();
  auto is_hole = [](int x, int y) { return x % 4 == 2 && y % 4 == 2; };
  PointCloud cloud;
  test::add_pixel_layer(cloud, c, [&](int x, int y) { return is_hole(x, y) ? 0.0 : 4.0; }, {255, 0, 0});
  const std::size_t front = cloud.size();
  test::add_pixel_layer(cloud, c, [](int, int) { return 6.0; }, {0, 0, 255});
  const std::size_t pixels = static_cast<std::size_t>(c.width * c.height);
  const std::size_t holes = pixels - front;
  VisibilitySettings s = test::pixel_mode();
  s.gaps = GapMode::fill;
  VisibilityResult r = compute_visibility(c, view(cloud), s);
  EXPECT_EQ(r.stats.visible, front);  // exactly the front plane
  EXPECT_EQ(r.stats.window_hidden, holes);
  EXPECT_EQ(r.stats.filled, holes);  // one inserted point per hidden pixel
  s.gaps = GapMode::hide;
  VisibilityResult hide = compute_visibility(c, view(cloud), s);
  EXPECT_EQ(hide.visible, r.visible);
  EXPECT_TRUE(hide.inserted.positions.empty());
  // Without stage 3 the back points in the holes stay visible.
  s.stages.window = false;
  VisibilityResult no_window = compute_visibility(c, view(cloud), s);
  EXPECT_EQ(no_window.stats.visible, pixels);
  EXPECT_TRUE(no_window.window_hidden.empty());
  s.stages.depth = false;
  s.stages.window = true;
  EXPECT_THROW(compute_visibility(c, view(cloud), s), Error);
}

TEST(ComputeVisibility, CloudWithoutNormalsSkipsStageOneWithAWarning) {
  PointCloud s = test::random_sphere({0, 0, 0}, 1, 5000, 8);
  s.normals.clear();
  VisibilityResult r = compute_visibility(sphere_camera(), view(s), test::pixel_mode());
  EXPECT_EQ(r.stats.back_points, 0u);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("no normals"), std::string::npos);
}

TEST(ComputeVisibility, EmptyCloudAndBadArrays) {
  VisibilityResult r = compute_visibility(sphere_camera(), PointsView{}, test::pixel_mode());
  EXPECT_EQ(r.stats.points_in, 0u);
  EXPECT_TRUE(r.visible.empty());
  std::vector<Vec3f> pos(3), nrm(2);
  PointsView bad{pos, nrm, {}};
  try {
    compute_visibility(sphere_camera(), bad, test::pixel_mode());
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("2 normals for 3 points"), std::string::npos);
  }
}

TEST(PointSpacing, GridSpacingIsRecovered) {
  PointCloud g = test::grid_plane(0, 9.9f, 0, 4.9f, 1, 100, 50);  // spacing 0.1
  EXPECT_NEAR(estimate_point_spacing(g.positions), 0.1, 1e-5);
  EXPECT_EQ(estimate_point_spacing(std::vector<Vec3f>{{1, 2, 3}}), 0.0);
}

}  // namespace
}  // namespace pointvis

namespace pointvis {
namespace {

// A front plane sampled every 4 pixels (gaps 3 pixels wide, beyond the 3x3 window) over a dense
// back plane. The window filter cannot see such gaps: pixel mode keeps back points visible between
// the front samples. Surface mode splats each front point over the spacing and hides them all.
TEST(ComputeVisibility, SurfaceModeClosesGapsWiderThanTheWindow) {
  Camera c = test::frontal_camera(64);
  PointCloud cloud;
  test::add_pixel_layer(cloud, c, [](int x, int y) { return x % 4 == 0 && y % 4 == 0 ? 4.0 : 0.0; }, {255, 0, 0});
  const std::size_t front = cloud.size();
  // The back plane is sampled as sparsely on screen, offset by half a period, so no back sample
  // has a front one in its 3x3 window; at twice the depth its world spacing is twice the front's.
  test::add_pixel_layer(cloud, c, [](int x, int y) { return (x + 2) % 4 == 0 && (y + 2) % 4 == 0 ? 8.0 : 0.0; },
                        {0, 0, 255});
  VisibilityResult p = compute_visibility(c, view(cloud), test::pixel_mode());
  std::size_t back_seen_pixel = 0;
  for (std::size_t i = front; i < cloud.size(); ++i) back_seen_pixel += p.visible[i];
  EXPECT_GT(back_seen_pixel, 0u);  // the paper's 3x3 window misses them

  VisibilitySettings surface;
  surface.mode = VisibilityMode::surface;
  VisibilityResult s = compute_visibility(c, view(cloud), surface);
  std::size_t front_seen = 0, back_seen = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) (i < front ? front_seen : back_seen) += s.visible[i];
  EXPECT_EQ(back_seen, 0u);
  EXPECT_EQ(front_seen, front);
}

TEST(ComputeVisibility, SurfaceModeSeesTheWallJustPastASilhouette) {
  // A square at depth 4 over the left half of the image, sampled every 2nd pixel, before a wall at
  // depth 8 sampled at every pixel: both have the same world spacing s, so the square's splats
  // (radius 2 s, 4 pixels at its depth) reach 4 pixels past its last column, over the wall.
  Camera c = test::frontal_camera(64);
  PointCloud cloud;
  constexpr int kEdge = 30;  // the square's last sampled column
  test::add_pixel_layer(cloud, c, [](int x, int y) { return x <= kEdge && x % 2 == 0 && y % 2 == 0 ? 4.0 : 0.0; }, {255, 0, 0});
  const std::size_t square = cloud.size();
  test::add_pixel_layer(cloud, c, [](int, int) { return 8.0; }, {0, 0, 255});
  VisibilitySettings s;
  s.mode = VisibilityMode::surface;
  const VisibilityResult r = compute_visibility(c, view(cloud), s);
  std::size_t square_seen = 0, past = 0, past_seen = 0, behind_seen = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto xy = test::pixel_of(c, cloud.positions[i]);
    ASSERT_TRUE(xy);
    const auto [x, y] = *xy;
    if (i < square) {
      square_seen += r.visible[i];
    } else if (x <= kEdge && y > 1 && y < 62) {
      behind_seen += r.visible[i];  // behind the square
    } else if (x >= kEdge + 2 && x <= kEdge + 4 && y > 4 && y < 59) {
      // Under the square's splats, past the pixels stage 3 flags next to its silhouette: seen,
      // since the square's splats end within reach on that side (mask_rules.h, past_a_splat_edge).
      ++past;
      past_seen += r.visible[i];
    }
  }
  EXPECT_EQ(square_seen, square);
  EXPECT_EQ(behind_seen, 0u);
  EXPECT_GT(past, 100u);
  EXPECT_EQ(past_seen, past);
  // Without normals the walk does not run (no back-point removal to hide the far side of an
  // object just inside its silhouette): the splats hide that band.
  PointCloud bare = cloud;
  bare.normals.clear();
  const VisibilityResult b = compute_visibility(c, view(bare), s);
  std::size_t past_seen_bare = 0;
  for (std::size_t i = square; i < bare.size(); ++i) {
    const auto xy = test::pixel_of(c, bare.positions[i]);
    ASSERT_TRUE(xy);
    const auto [x, y] = *xy;
    if (x >= kEdge + 2 && x <= kEdge + 3 && y > 4 && y < 59) past_seen_bare += b.visible[i];
  }
  EXPECT_EQ(past_seen_bare, 0u);
}


// A square at depth 4 over the image's columns x < kEdge, sampled at random (as points sampled on a
// mesh are: its last points lie up to a spacing or so short of its edge), before a wall at depth 8
// with a point at every pixel centre. Truth by construction: a wall point is hidden when its pixel
// centre lies left of the edge. The square's splats reach up to their radius past its last points,
// over the wall on both sides of the edge; past_a_splat_edge (mask_rules.h) must give back the wall
// beyond the edge but not the wall behind the square's rim.
struct SquareBeforeAWall {
  static constexpr double kEdge = 128;
  Camera camera = test::frontal_camera(256);
  PointCloud cloud;
  std::size_t square = 0;  // the square's points come first
  // The square's own spacing (the wall's points outnumber it): its mean gap, sqrt(6) pixels at its
  // depth.
  double gap = std::sqrt(6.0);
  VisibilitySettings settings;

  SquareBeforeAWall() {
    constexpr std::size_t kSquarePoints = 128 * 256 / 6;  // about one point per 6 pixels
    const Vec3d eye = eye_position(camera);
    for (std::size_t k = 0; k < kSquarePoints; ++k) {
      const double u = kEdge * detail::uniform_open_zero(detail::hash64(7, 2 * k));
      const double v = 256.0 * detail::uniform_open_zero(detail::hash64(7, 2 * k + 1));
      const Vec3d p = unproject(camera, u, v, 4.0);
      cloud.positions.push_back(to_float(p));
      cloud.normals.push_back(to_float(normalize(eye - p)));
      cloud.colors.push_back({255, 0, 0});
    }
    square = cloud.size();
    test::add_pixel_layer(cloud, camera, [](int, int) { return 8.0; }, {0, 0, 255});
    settings.mode = VisibilityMode::surface;
    settings.point_spacing = gap * 4.0 / camera.fy;  // in world units
  }
  // Where a wall point's pixel centre lies: -1 deep behind the square (more than 3 gaps inside its
  // rim), 1 in the band 0.5 to 2 gaps inside the rim, 2 from 0.5 to 1.5 gaps beyond the edge, 0
  // elsewhere (and near the image's top and bottom rows); -2 off the image (none should be).
  int band(std::size_t i) const {
    const auto xy = test::pixel_of(camera, cloud.positions[i]);
    if (!xy) return -2;
    const auto [x, y] = *xy;
    if (y < 8 || y > 247) return 0;
    const double centre = x + 0.5;
    if (centre < kEdge - 3 * gap) return -1;
    if (centre > kEdge - 2 * gap && centre < kEdge - 0.5 * gap) return 1;
    if (centre > kEdge + 0.5 * gap && centre < kEdge + 1.5 * gap) return 2;
    return 0;
  }
  struct Seen {
    std::size_t square = 0, inside = 0, inside_seen = 0, beyond = 0, beyond_seen = 0, deep_seen = 0, off_image = 0;
    double inside_fraction() const { return static_cast<double>(inside_seen) / static_cast<double>(inside); }
    double beyond_fraction() const { return static_cast<double>(beyond_seen) / static_cast<double>(beyond); }
  };
  Seen seen(const std::vector<std::uint8_t>& visible) const {
    Seen out;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      if (i < square) {
        out.square += visible[i];
        continue;
      }
      switch (band(i)) {
        case -2: ++out.off_image; break;
        case -1: out.deep_seen += visible[i]; break;
        case 1: ++out.inside; out.inside_seen += visible[i]; break;
        case 2: ++out.beyond; out.beyond_seen += visible[i]; break;
        default: break;
      }
    }
    return out;
  }
};

TEST(ComputeVisibility, SurfaceModeHidesTheWallJustInsideARandomlySampledSilhouette) {
  // A walk that reaches twice the splat radius (before) called most of a two-spacing band inside
  // the square's rim seen.
  const SquareBeforeAWall scene;
  const VisibilityResult r = compute_visibility(scene.camera, view(scene.cloud), scene.settings);
  const SquareBeforeAWall::Seen seen = scene.seen(r.visible);
  ASSERT_EQ(seen.off_image, 0u);
  ASSERT_GT(seen.inside, 500u);
  ASSERT_GT(seen.beyond, 500u);
  std::printf("square seen %zu of %zu; wall behind the rim seen %zu of %zu (%.3f), beyond the edge %zu of %zu (%.3f), deep %zu\n",
              seen.square, scene.square, seen.inside_seen, seen.inside, seen.inside_fraction(), seen.beyond_seen,
              seen.beyond, seen.beyond_fraction(), seen.deep_seen);
  EXPECT_GT(seen.square, scene.square * 99 / 100);
  EXPECT_EQ(seen.deep_seen, 0u);
  EXPECT_LT(seen.inside_fraction(), 0.2);  // 0.103 measured; 0.748 with the two-radius walk
  EXPECT_GT(seen.beyond_fraction(), 0.8);  // 1.000 measured, with either walk
  // The fast path agrees point for point.
  std::vector<std::uint8_t> fast(scene.cloud.size());
  VisibilityScratch scratch;
  compute_visible_mask(scene.camera, view(scene.cloud), scene.settings, fast, scratch);
  EXPECT_EQ(fast, r.visible);
}

TEST(ComputeVisibility, SurfaceModeGrowsASilhouettesReachWithTheCloudsThicknessNotAPointsSpike) {
  // The same scene with a thickness per point: a thin cloud (a tenth of the square's spacing)
  // whose wall points behind and beyond the square's rim carry a spike of 1.5 spacings (as a
  // point's thickness has at silhouettes and thin parts). The reach grows with the smaller of the
  // point's thickness and the cloud's median (VisibilitySettings::thickness_median): here one
  // radius, so the band inside the rim stays hidden; with the median taken as large as the spike
  // the walk reaches two radii and sees it.
  SquareBeforeAWall scene;
  const double spacing = scene.settings.point_spacing;
  std::vector<float> thickness(scene.cloud.size(), static_cast<float>(0.1 * spacing));
  for (std::size_t i = scene.square; i < scene.cloud.size(); ++i)
    if (scene.band(i) > 0) thickness[i] = static_cast<float>(1.5 * spacing);
  scene.settings.point_thickness = thickness;
  const VisibilityResult worked_out = compute_visibility(scene.camera, view(scene.cloud), scene.settings);
  const SquareBeforeAWall::Seen thin = scene.seen(worked_out.visible);
  EXPECT_EQ(thin.deep_seen, 0u);
  EXPECT_GT(thin.beyond_fraction(), 0.8);
  EXPECT_LT(thin.inside_fraction(), 0.2);
  // Given, the median the call works out (0.1 spacing) gives the same mask, on both paths.
  VisibilitySettings given = scene.settings;
  given.thickness_median = 0.1 * spacing;
  std::vector<std::uint8_t> fast(scene.cloud.size());
  VisibilityScratch scratch;
  compute_visible_mask(scene.camera, view(scene.cloud), given, fast, scratch);
  EXPECT_EQ(fast, worked_out.visible);
  // The points in reverse order: the worked-out median is the same, and so is each point's answer.
  PointCloud reversed;
  std::vector<float> reversed_thickness;
  for (std::size_t i = scene.cloud.size(); i-- > 0;) {
    reversed.positions.push_back(scene.cloud.positions[i]);
    reversed.normals.push_back(scene.cloud.normals[i]);
    reversed_thickness.push_back(thickness[i]);
  }
  VisibilitySettings reversed_settings = scene.settings;
  reversed_settings.point_thickness = reversed_thickness;
  const VisibilityResult back = compute_visibility(scene.camera, view(reversed), reversed_settings);
  for (std::size_t i = 0; i < scene.cloud.size(); ++i)
    ASSERT_EQ(back.visible[scene.cloud.size() - 1 - i], worked_out.visible[i]) << "point " << i;
  // A median as thick as the spike: the wall behind the rim is reached by the longer walk.
  VisibilitySettings thick = scene.settings;
  thick.thickness_median = 1.5 * spacing;
  const SquareBeforeAWall::Seen spiked = scene.seen(compute_visibility(scene.camera, view(scene.cloud), thick).visible);
  std::printf("wall behind the rim seen: with the worked-out median (0.1 spacing) %.3f, with a median as thick as the spike %.3f\n",
              thin.inside_fraction(), spiked.inside_fraction());
  EXPECT_GT(spiked.inside_fraction(), thin.inside_fraction() + 0.3);
}

TEST(ComputeVisibility, SurfaceModeKeepsADenseNoisyLayerWholeWithTheTypicalThicknessBand) {
  // A plane at depth 4, 4 points per pixel, each moved along its ray by Gaussian noise of 4 pixel
  // footprints (as a dense scan's range noise is, many times its spacing), and a wall 30 noise
  // deviations behind it. Every point knows its thickness, the noise. Truth by construction: the
  // whole plane is seen, the wall is not. With a spacing of one footprint the splat disks are 4
  // pixels wide, so a pixel's front surface is the nearest of some 50 noisy points, about 2.3
  // deviations in front of the plane, and a plane point lies up to 3 behind it: the thickness
  // floor alone (4 deviations) hides the far part of the layer (0.9816 of it seen, measured; 0.9515
  // before the pixel's winner's plane, mask_rules.h on_its_winners_plane, kept most of the rest);
  // the band of 8 typical thicknesses (VisibilitySettings::typical_thickness_band) keeps it all
  // (1.0000).
  const Camera c = test::frontal_camera(128);
  const double footprint = 4.0 / c.fy, sigma = 4 * footprint;
  PointCloud cloud;
  const Vec3d eye = eye_position(c);
  constexpr std::size_t kPlanePoints = 4 * 128 * 128;
  for (std::size_t k = 0; k < kPlanePoints; ++k) {
    const double u = 128.0 * detail::uniform_open_zero(detail::hash64(11, 3 * k));
    const double v = 128.0 * detail::uniform_open_zero(detail::hash64(11, 3 * k + 1));
    const Vec3d p = unproject(c, u, v, 4.0 + sigma * detail::standard_normal(11, 3 * k + 2));
    cloud.positions.push_back(to_float(p));
    cloud.normals.push_back(to_float(normalize(eye - p)));
    cloud.colors.push_back({255, 0, 0});
  }
  test::add_pixel_layer(cloud, c, [&](int, int) { return 4.0 + 30 * sigma; }, {0, 0, 255});
  const std::vector<float> thickness(cloud.size(), static_cast<float>(sigma));
  VisibilitySettings s;
  s.mode = VisibilityMode::surface;
  s.point_spacing = footprint;  // the splats' scale (the true spacing is half that)
  s.point_thickness = thickness;
  // The plane's share seen away from the image's border, and the wall points seen.
  auto seen = [&](const VisibilitySettings& settings) {
    const VisibilityResult r = compute_visibility(c, view(cloud), settings);
    std::size_t plane = 0, plane_seen = 0, wall_seen = 0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const auto xy = test::pixel_of(c, cloud.positions[i]);
      if (!xy || (*xy)[0] < 8 || (*xy)[0] > 119 || (*xy)[1] < 8 || (*xy)[1] > 119) continue;
      if (i < kPlanePoints) {
        ++plane;
        plane_seen += r.visible[i];
      } else {
        wall_seen += r.visible[i];
      }
    }
    return std::pair{static_cast<double>(plane_seen) / static_cast<double>(plane), wall_seen};
  };
  const auto [with_band, wall_with_band] = seen(s);
  VisibilitySettings floor_alone = s;
  floor_alone.typical_thickness_band = 0;
  const auto [without_band, wall_without_band] = seen(floor_alone);
  std::printf("noisy plane seen: %.4f with the band, %.4f with the thickness floor alone; wall seen %zu, %zu\n", with_band,
              without_band, wall_with_band, wall_without_band);
  EXPECT_GT(with_band, 0.99);
  EXPECT_LT(without_band, with_band - 0.01);
  EXPECT_EQ(wall_with_band, 0u);
  EXPECT_EQ(wall_without_band, 0u);
  // The fast path agrees point for point.
  std::vector<std::uint8_t> fast(cloud.size());
  VisibilityScratch scratch;
  compute_visible_mask(c, view(cloud), s, fast, scratch);
  EXPECT_EQ(fast, compute_visibility(c, view(cloud), s).visible);
}

TEST(ComputeVisibility, SurfaceModeSeesTheWallBesideASilhouetteButNotThroughAHole) {
  // A square at depth 4 over the left half of the image before a wall at depth 8, both sampled at
  // every pixel, with a one-pixel hole in the square. The splats are held within each point's own
  // pixel (a spacing of a tenth of a pixel), so only stage 3 decides: the paper's window flags the
  // wall's first column past the square's edge and the wall point seen through the hole alike
  // (both lie on the far side of a jump in their 3x3 window). Past the edge the square lies on one
  // side only and the wall goes on beyond: seen in surface mode. In the hole the square lies on
  // every side: hidden (mask_rules.h, window_beside_a_silhouette).
  Camera c = test::frontal_camera(64);
  PointCloud cloud;
  constexpr int kEdge = 30, kHoleX = 12, kHoleY = 20;
  test::add_pixel_layer(cloud, c, [](int x, int y) { return x <= kEdge && !(x == kHoleX && y == kHoleY) ? 4.0 : 0.0; },
                        {255, 0, 0});
  const std::size_t square = cloud.size();
  test::add_pixel_layer(cloud, c, [](int, int) { return 8.0; }, {0, 0, 255});
  VisibilitySettings s;
  s.mode = VisibilityMode::surface;
  s.point_spacing = 0.1 * 4.0 / c.fy;  // a tenth of a pixel at the square's depth
  const VisibilityResult r = compute_visibility(c, view(cloud), s);
  std::size_t square_seen = 0, beside = 0, beside_flagged = 0, beside_seen = 0, behind_seen = 0, far_seen = 0, far = 0;
  std::size_t hole = 0, hole_flagged = 0, hole_seen = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto xy = test::pixel_of(c, cloud.positions[i]);
    ASSERT_TRUE(xy);
    const auto [x, y] = *xy;
    if (i < square) {
      square_seen += r.visible[i];
    } else if (x == kHoleX && y == kHoleY) {
      ++hole;
      hole_flagged += r.window_hidden[i];
      hole_seen += r.visible[i];
    } else if (x <= kEdge) {
      behind_seen += r.visible[i];
    } else if (x == kEdge + 1) {
      ++beside;
      beside_flagged += r.window_hidden[i];
      beside_seen += r.visible[i];
    } else {
      ++far;
      far_seen += r.visible[i];
    }
  }
  EXPECT_EQ(square_seen, square);
  EXPECT_EQ(behind_seen, 0u);
  EXPECT_EQ(far_seen, far);
  ASSERT_EQ(beside, 64u);
  EXPECT_EQ(beside_flagged, beside);  // stage 3 flags the column, as the paper does
  EXPECT_EQ(beside_seen, beside);
  ASSERT_EQ(hole, 1u);
  EXPECT_EQ(hole_flagged, 1u);
  EXPECT_EQ(hole_seen, 0u);
  // The paper's rule, pixel mode, is unchanged: the column past the edge stays hidden.
  VisibilitySettings pixel = s;
  pixel.mode = VisibilityMode::pixel;
  const VisibilityResult p = compute_visibility(c, view(cloud), pixel);
  std::size_t flagged_seen_pixel = 0;
  for (std::size_t i = square; i < cloud.size(); ++i) flagged_seen_pixel += r.window_hidden[i] && p.visible[i];
  EXPECT_EQ(flagged_seen_pixel, 0u);
  // The fast path agrees point for point.
  std::vector<std::uint8_t> fast(cloud.size());
  VisibilityScratch scratch;
  compute_visible_mask(c, view(cloud), s, fast, scratch);
  EXPECT_EQ(fast, r.visible);
}

// A floor seen from 3 degrees above its plane, with its own normals and a ball standing on it: at
// that angle the floor within one pixel spans about 20 times the pixel's footprint in depth, more
// than the tolerance's widening (held to 4 x) covers, and points off their pixel's centre were
// hidden behind the front of their own floor. The front's step from pixel to pixel (mask_rules.h,
// front_depth_step) covers them; the floor behind the ball, past its silhouette, stays hidden.
// Truth by construction: a floor point in the image is visible unless the segment to the eye
// crosses the ball, a ball point when it faces the eye.
TEST(ComputeVisibility, SurfaceModeSeesAFloorAtAGrazingAngleButNotBehindTheBallOnIt) {
  const test::BallOnAFloor ball = test::ball_on_a_floor(60000, 11, 8000, 12);
  const PointCloud& scene = ball.cloud;
  const double elevation = 3 * std::numbers::pi / 180;
  const Camera camera = test::look_at({0.4, 4 * std::sin(elevation), 4 * std::cos(elevation)}, {0, 0.1, 0}, 512, 512);
  VisibilitySettings settings;
  settings.mode = VisibilityMode::surface;
  const VisibilityResult r = compute_visibility(camera, view(scene), settings);
  const test::BallOnAFloor::Score score = ball.score(camera, r.visible);
  const double f1 = score.f1(), floor_recall = score.floor_recall();
  const std::size_t behind_ball = score.behind_ball, behind_ball_seen = score.behind_ball_seen;
  std::printf("floor recall %.4f (%zu of %zu), floor behind the ball seen %zu of %zu, F1 %.4f\n", floor_recall,
              score.floor_seen, score.floor_visible, behind_ball_seen, behind_ball, f1);
  // Measured: floor recall 0.899, F1 0.951, 10 of the 2840 floor points behind the ball seen; without
  // the step 0.798 and 0.898 (4 seen). 1.5 steps gave 0.969 and 0.985 here, but cost the clean
  // cases of bench/accuracy (mask_rules.h).
  EXPECT_GT(floor_recall, 0.87);
  EXPECT_GT(f1, 0.93);
  ASSERT_GT(behind_ball, 100u);
  EXPECT_LT(static_cast<double>(behind_ball_seen), 0.05 * static_cast<double>(behind_ball));
  // The fast path agrees point for point.
  std::vector<std::uint8_t> fast(scene.size());
  VisibilityScratch scratch;
  compute_visible_mask(camera, view(scene), settings, fast, scratch);
  EXPECT_EQ(fast, r.visible);
}

// The same floor seen from 3 degrees, with noise of 2 point spacings across it (uniform, as a
// scan's range noise leaves a floor seen obliquely) and its thickness known per point (as the
// estimate gives it): within one pixel the nearest noisy floor point lies far in front of the
// others, farther than the thickness band and the front's step reach. Where the pixel's winner
// lies on the point's own tangent plane within its noise, the two are one surface (mask_rules.h,
// on_its_winners_plane); the floor behind the ball, whose winners lie on the ball, stays hidden.
// Truth by construction on the points before the noise.
TEST(ComputeVisibility, SurfaceModeSeesANoisyFloorAtAGrazingAngleButNotBehindTheBallOnIt) {
  const test::BallOnAFloor ball = test::ball_on_a_floor(60000, 11, 8000, 12);
  PointCloud scene = ball.cloud;
  const double spacing = estimate_point_spacing(scene.positions);
  const float amplitude = static_cast<float>(2 * spacing);
  std::vector<float> thickness(scene.size(), 0.0f);
  for (std::size_t i = 0; i < scene.size(); ++i) {
    if (!ball.on_floor(i)) continue;
    scene.positions[i].y += amplitude * static_cast<float>(2 * detail::uniform_open_zero(detail::hash64(5, i)) - 1);
    thickness[i] = amplitude / std::sqrt(3.0f);  // the rms of that noise
  }
  const double elevation = 3 * std::numbers::pi / 180;
  const Camera camera = test::look_at({0.4, 4 * std::sin(elevation), 4 * std::cos(elevation)}, {0, 0.1, 0}, 512, 512);
  VisibilitySettings settings;
  settings.mode = VisibilityMode::surface;
  settings.point_thickness = thickness;
  const VisibilityResult r = compute_visibility(camera, view(scene), settings);
  const test::BallOnAFloor::Score score = ball.score(camera, r.visible);
  std::printf("floor recall %.4f (%zu of %zu), floor behind the ball seen %zu of %zu, F1 %.4f\n", score.floor_recall(),
              score.floor_seen, score.floor_visible, score.behind_ball_seen, score.behind_ball, score.f1());
  // Measured: floor recall 0.674, F1 0.824, 71 of the 2840 floor points behind the ball seen;
  // without the winner's plane 0.497, 0.700 and 30; with the winner held to its front only 0.514,
  // with the winner's whole test (its walk too) 0.769. Since the tolerance's spacing term where the
  // thickness is known is 3, widened up to 1 / 0.15 (surface_rule.h), and the widening is held to
  // the front's own (mask_rules.h, front_surface_cos): 0.671, 0.821 and 68; with 3 widened up to
  // 1 / 0.25 as before, 0.511.
  EXPECT_GT(score.floor_recall(), 0.62);
  EXPECT_GT(score.f1(), 0.78);
  ASSERT_GT(score.behind_ball, 100u);
  EXPECT_LT(static_cast<double>(score.behind_ball_seen), 0.05 * static_cast<double>(score.behind_ball));
  std::vector<std::uint8_t> fast(scene.size());
  VisibilityScratch scratch;
  compute_visible_mask(camera, view(scene), settings, fast, scratch);
  EXPECT_EQ(fast, r.visible);
}

// A wall seen face-on standing on a floor seen from 7 degrees above it, both sampled on grids with
// their exact normals. The floor points just behind the wall lie within a few tolerances of the
// wall's front, and the floor's own angle widened their tolerance up to 4 x: seen. The widening
// is for a point on the front's own surface; the wall's front is flat, so it gets none there
// (mask_rules.h, front_surface_cos), while the floor in front of the wall and beside it, whose
// front is the floor itself, keeps it. Truth by construction: a floor point is hidden when the
// segment to the eye crosses the wall; every wall point faces the eye.
TEST(ComputeVisibility, SurfaceModeHidesAFloorJustBehindAWallSeenFaceOn) {
  PointCloud scene;
  constexpr float kWallHalfWidth = 0.5f, kWallHeight = 0.6f;
  for (int i = 0; i <= 300; ++i)
    for (int j = 0; j <= 400; ++j) {
      scene.positions.push_back({-1.5f + 0.01f * static_cast<float>(i), 0.0f, -3.0f + 0.01f * static_cast<float>(j)});
      scene.normals.push_back({0, 1, 0});
    }
  const std::size_t floor_points = scene.size();
  for (int i = 0; i <= 100; ++i)
    for (int j = 1; j <= 60; ++j) {
      scene.positions.push_back({-kWallHalfWidth + 0.01f * static_cast<float>(i), 0.01f * static_cast<float>(j), 0.0f});
      scene.normals.push_back({0, 0, 1});
    }
  const Vec3d eye{0, 0.5, 4};
  const Camera camera = test::look_at(eye, {0, 0, -0.5}, 256, 256);
  VisibilitySettings settings;
  settings.mode = VisibilityMode::surface;
  const VisibilityResult r = compute_visibility(camera, view(scene), settings);
  // Truth: the segment from a floor point p to the eye meets the wall's plane z = 0 at height
  // 0.5 (-p.z) / (4 - p.z) and x = p.x (4 / (4 - p.z)).
  std::size_t behind = 0, behind_seen = 0, floor_visible = 0, floor_seen = 0, wall_seen = 0;
  for (std::size_t i = 0; i < scene.size(); ++i) {
    if (!test::pixel_of(camera, scene.positions[i])) continue;
    if (i >= floor_points) {
      wall_seen += r.visible[i];
      continue;
    }
    const Vec3f p = scene.positions[i];
    const double t = -static_cast<double>(p.z) / (4 - static_cast<double>(p.z));
    const double x_at_wall = static_cast<double>(p.x) * (1 - t), y_at_wall = 0.5 * t;
    const bool hidden = p.z < 0 && std::abs(x_at_wall) <= kWallHalfWidth && y_at_wall <= kWallHeight;
    if (hidden) {
      ++behind;
      behind_seen += r.visible[i];
    } else {
      ++floor_visible;
      floor_seen += r.visible[i];
    }
  }
  const std::size_t wall = scene.size() - floor_points;
  std::printf("floor behind the wall seen %zu of %zu, floor recall %.4f (%zu of %zu), wall seen %zu of %zu\n", behind_seen,
              behind, static_cast<double>(floor_seen) / static_cast<double>(floor_visible), floor_seen, floor_visible, wall_seen,
              wall);
  // Measured: 707 of the 41,299 floor points behind the wall seen (those within the unwidened
  // tolerance, next to the wall's foot), floor recall 0.9945; with the floor's own widening 1,949
  // and 0.9970.
  ASSERT_GT(behind, 10000u);
  EXPECT_LT(static_cast<double>(behind_seen), 0.025 * static_cast<double>(behind));
  EXPECT_GT(static_cast<double>(floor_seen), 0.98 * static_cast<double>(floor_visible));
  EXPECT_EQ(wall_seen, wall);
  std::vector<std::uint8_t> fast(scene.size());
  VisibilityScratch scratch;
  compute_visible_mask(camera, view(scene), settings, fast, scratch);
  EXPECT_EQ(fast, r.visible);
}

}  // namespace
}  // namespace pointvis
