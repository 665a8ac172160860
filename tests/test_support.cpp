#include "test_support.h"

#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace pointvis::test {

TempDir::TempDir() {
  std::random_device rd;
  for (int attempt = 0; attempt < 100; ++attempt) {
    auto p = std::filesystem::temp_directory_path() / ("pointvis-test-" + std::to_string(rd()));
    if (std::filesystem::create_directory(p)) {
      path_ = p;
      return;
    }
  }
  throw std::runtime_error("could not create a temporary folder");
}

TempDir::TempDir(TempDir&& other) noexcept : path_(std::exchange(other.path_, {})) {}

TempDir::~TempDir() {
  if (path_.empty()) return;  // moved from
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::string data_path(const std::string& name) { return std::string(POINTVIS_DATA_DIR) + "/" + name; }
std::string corpus_path(const std::string& name) { return std::string(POINTVIS_TEST_CORPUS_DIR) + "/" + name; }
std::string cli_path() { return POINTVIS_CLI_PATH; }

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  if (!f) throw std::runtime_error("cannot write " + path);
}

void write_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!f) throw std::runtime_error("cannot write " + path);
}

std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read " + path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::vector<std::string> names_in(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

int run_command(const std::string& command, std::string* output) {
  std::string cmd = command + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) throw std::runtime_error("popen failed: " + command);
  std::string out;
  std::array<char, 4096> buf{};
  while (std::size_t n = fread(buf.data(), 1, buf.size(), pipe)) out.append(buf.data(), n);
  int status = pclose(pipe);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 255;
}

std::string shell_quote(const std::string& s) {
  std::string r = "'";
  for (char c : s) r += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return r + "'";
}

int pointvis_cli(const std::string& args, std::string* output) {
  // A test of the command line fails, never skips, where the binary is missing: a test that skips
  // when what it tests is gone cannot fail.
  if (cli_path().empty()) {
    ADD_FAILURE() << "the pointvis binary is not built (POINTVIS_CLI_PATH is empty); the CLI tests need it";
    if (output) output->clear();
    return -1;
  }
  return run_command(shell_quote(cli_path()) + " " + args, output);
}

Camera look_at(Vec3d eye, Vec3d target, int width, int height, double fov_y_deg, Vec3d up) {
  return make_look_at_camera(
      {.eye = eye, .target = target, .up = up, .fov_y_deg = fov_y_deg, .width = width, .height = height, .ortho_height = 0});
}

std::string camera_list_json(const std::vector<Camera>& cameras) {
  std::string list = "[";
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    if (k > 0) list.push_back(',');
    list.append(camera_to_json(cameras[k]));
  }
  list.push_back(']');
  return list;
}

PointCloud grid_plane(float x0, float x1, float y0, float y1, float z, int nx, int ny, bool normal_up) {
  PointCloud c;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      float x = nx == 1 ? x0 : x0 + (x1 - x0) * static_cast<float>(i) / static_cast<float>(nx - 1);
      float y = ny == 1 ? y0 : y0 + (y1 - y0) * static_cast<float>(j) / static_cast<float>(ny - 1);
      c.positions.push_back({x, y, z});
      c.normals.push_back({0, 0, normal_up ? 1.0f : -1.0f});
    }
  return c;
}

PointCloud random_sphere(Vec3f center, float radius, std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  PointCloud c;
  c.positions.reserve(n);
  c.normals.reserve(n);
  while (c.positions.size() < n) {
    Vec3d d{g(rng), g(rng), g(rng)};
    double l = length(d);
    if (l < 1e-9) continue;
    Vec3f u = to_float(d * (1.0 / l));
    c.positions.push_back(center + u * radius);
    c.normals.push_back(u);
  }
  return c;
}

BallOnAFloor ball_on_a_floor(std::size_t floor_points, std::uint64_t floor_seed, std::size_t ball_points,
                             std::uint64_t ball_seed) {
  BallOnAFloor s;
  std::mt19937_64 random(floor_seed);
  std::uniform_real_distribution<float> along(-2, 2);
  for (std::size_t i = 0; i < floor_points; ++i) {
    const float x = along(random), z = along(random);
    s.cloud.positions.push_back({x, 0, z});
    s.cloud.normals.push_back({0, 1, 0});
  }
  const PointCloud ball = random_sphere(s.centre, s.radius, ball_points, ball_seed);
  for (std::size_t i = 0; i < ball.size(); ++i)
    if (ball.positions[i].y > 0.002f) {
      s.cloud.positions.push_back(ball.positions[i]);
      s.cloud.normals.push_back(ball.normals[i]);
    }
  return s;
}

bool BallOnAFloor::visible_from(Vec3d eye, std::size_t i) const {
  const Vec3d p = to_double(cloud.positions[i]), c = to_double(centre);
  if (!on_floor(i)) return dot(p - c, eye - p) > 0;
  // The segment eye -> p against the ball (p itself on the ball counts as not crossing it).
  const Vec3d d = p - eye, m = eye - c;
  const double a = dot(d, d), b = dot(m, d), k = dot(m, m) - static_cast<double>(radius) * radius;
  const double disc = b * b - a * k;
  if (disc <= 0) return true;
  const double t = (-b - std::sqrt(disc)) / a;
  return !(t > 0 && t < 1 - 1e-3);
}

BallOnAFloor::Score BallOnAFloor::score(const Camera& camera, std::span<const std::uint8_t> mask) const {
  const Vec3d eye = eye_position(camera);
  Score s;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (pixel_of(camera, to_double(cloud.positions[i])) < 0) continue;
    const bool truth = visible_from(eye, i), seen = mask[i] != 0;
    s.tp += truth && seen;
    s.fp += !truth && seen;
    s.fn += truth && !seen;
    if (on_floor(i)) {
      (truth ? s.floor_visible : s.behind_ball) += 1;
      (truth ? s.floor_seen : s.behind_ball_seen) += seen;
    }
  }
  return s;
}

PointCloud concat(const PointCloud& a, const PointCloud& b) {
  PointCloud c;
  c.positions = a.positions;
  c.positions.insert(c.positions.end(), b.positions.begin(), b.positions.end());
  if (a.has_normals() && b.has_normals()) {
    c.normals = a.normals;
    c.normals.insert(c.normals.end(), b.normals.begin(), b.normals.end());
  }
  if (a.has_colors() && b.has_colors()) {
    c.colors = a.colors;
    c.colors.insert(c.colors.end(), b.colors.begin(), b.colors.end());
  }
  return c;
}

}  // namespace pointvis::test
