// Two parallel squares of points facing a camera: the near one (z = 0, half size 1) hides the far
// one (z = -1, half size 0.5) completely, since seen from z = 3 the far square spans 0.5 / 4 of
// the distance and the near one 1 / 3. Asks pointvis which points the camera sees, checks that
// against Embree's ray cast of the same squares as triangles, and writes the picture. Exit 0 only
// when the answer is right: a check that pointvis installed, links with its dependencies and works.
#include <cstdio>
#include <cstdint>
#include <exception>
#include <string>
#include <vector>

#include <pointvis/pointvis.h>

namespace {

// A grid of n x n points on the square |x|, |y| <= half at height z, normals +z; plus its two
// triangles (counter-clockwise seen from +z) appended to `mesh`.
void add_square(pointvis::PointCloud& cloud, pointvis::Mesh& mesh, float half, float z, int n) {
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const float x = -half + 2 * half * (static_cast<float>(i) + 0.5f) / static_cast<float>(n);
      const float y = -half + 2 * half * (static_cast<float>(j) + 0.5f) / static_cast<float>(n);
      cloud.positions.push_back({x, y, z});
      cloud.normals.push_back({0, 0, 1});
    }
  const auto base = static_cast<std::uint32_t>(mesh.positions.size());
  mesh.positions.insert(mesh.positions.end(), {{-half, -half, z}, {half, -half, z}, {half, half, z}, {-half, half, z}});
  mesh.triangles.push_back({base, base + 1, base + 2});
  mesh.triangles.push_back({base, base + 2, base + 3});
}

}  // namespace

int main(int argc, char** argv) try {
  const std::string png = argc > 1 ? argv[1] : "two_planes.png";
  pointvis::PointCloud cloud;
  pointvis::Mesh mesh;
  const int n = 120;
  add_square(cloud, mesh, 1.0f, 0.0f, n);   // points [0, n*n): near
  add_square(cloud, mesh, 0.5f, -1.0f, n);  // points [n*n, 2*n*n): far, hidden
  const std::size_t near_count = static_cast<std::size_t>(n) * n;

  pointvis::LookAt look;
  look.eye = {0, 0, 3};
  look.target = {0, 0, 0};
  look.fov_y_deg = 60;
  look.width = look.height = 256;
  const pointvis::Camera camera = pointvis::make_look_at_camera(look);

  pointvis::VisibilitySettings settings;
  settings.mode = pointvis::VisibilityMode::surface;
  const pointvis::VisibilityResult result = pointvis::compute_visibility(camera, pointvis::view(cloud), settings);
  const std::vector<std::uint8_t> truth = pointvis::ray_cast_visibility(mesh, camera, cloud.positions);

  std::size_t near_seen = 0, far_seen = 0, near_true = 0, far_true = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    (i < near_count ? near_seen : far_seen) += result.visible[i];
    (i < near_count ? near_true : far_true) += truth[i];
  }
  std::printf("pointvis: near square %zu of %zu points visible, far square %zu of %zu\n", near_seen,
              near_count, far_seen, cloud.size() - near_count);
  std::printf("ray cast: near square %zu visible, far square %zu\n", near_true, far_true);

  pointvis::RenderSettings look_settings;
  look_settings.splat_size = 2;  // the grid is about 1.5 pixels apart on screen
  look_settings.background = {40, 44, 52};
  pointvis::write_png(png, pointvis::render_points(camera, pointvis::view(cloud), result.visible, look_settings));
  const pointvis::Image image = pointvis::read_image(png);
  std::printf("wrote %s (%d x %d)\n", png.c_str(), image.width, image.height);

  const bool right = near_seen == near_count && far_seen == 0 && near_true == near_count && far_true == 0 &&
                     image.width == look.width && image.height == look.height;
  std::printf("%s\n", right ? "ok" : "WRONG: expected every near point visible and every far point hidden");
  return right ? 0 : 1;
} catch (const std::exception& e) {
  std::fprintf(stderr, "two_planes: %s\n", e.what());
  return 1;
}
