// Helpers shared by the tests: temporary folders, data paths, small synthetic scenes.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/error.h"
#include "pointvis/point_cloud.h"
#include "pointvis/visibility.h"

namespace pointvis::test {

/// A fresh empty folder under the system temp dir, removed when the object dies. Moving it hands
/// the folder on (a helper can return the inputs it wrote with their folder); the moved-from one
/// holds none. Not copyable: declaring the move deletes the copies.
class TempDir {
 public:
  TempDir();
  TempDir(TempDir&& other) noexcept;
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

std::string data_path(const std::string& name);           ///< data/ in the repository
std::string corpus_path(const std::string& name);         ///< tests/corpus
std::string cli_path();                                   ///< the built pointvis binary

void write_text(const std::string& path, const std::string& text);
void write_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes);
std::string read_text(const std::string& path);
/// The names of the entries of folder `dir`, sorted.
std::vector<std::string> names_in(const std::filesystem::path& dir);

/// Runs a shell command, returns its exit status (0..255) and fills `output` with stdout+stderr.
int run_command(const std::string& command, std::string* output = nullptr);
/// `s` as one POSIX shell word (single quotes, embedded ones escaped).
std::string shell_quote(const std::string& s);
/// Runs `pointvis ARGS` (the built binary, cli_path()) as run_command does; a test failure (and -1)
/// when the binary is not built.
int pointvis_cli(const std::string& args, std::string* output = nullptr);

/// Runs `f`, which must throw pointvis::Error of `kind`, and returns the error (a test failure, and an
/// empty error of that kind, when it throws nothing or another kind).
template <class F>
Error expect_error(ErrorKind kind, F&& f) {
  try {
    std::forward<F>(f)();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), kind) << e.what();
    return e;
  }
  ADD_FAILURE() << "expected a pointvis::Error";
  return Error(kind, {}, "");
}

/// expect_error(ErrorKind::bad_input, f): what every reader's test of a malformed file asks.
template <class F>
Error expect_bad_input(F&& f) {
  return expect_error(ErrorKind::bad_input, std::forward<F>(f));
}

/// The name INSTANTIATE_TEST_SUITE_P gives a corpus case whose parameter has a `file` member: the
/// file name up to its first '.' ("nan_offset.las" -> "nan_offset"), since test names may hold
/// letters, digits and '_' only.
struct CorpusCaseName {
  template <class Param>
  std::string operator()(const ::testing::TestParamInfo<Param>& info) const {
    const std::string file = info.param.file;
    return file.substr(0, file.find('.'));
  }
};

/// The settings of the paper's rule, one point per pixel (VisibilityMode::pixel), the rest at
/// their defaults: for the tests of that rule (the library's default is surface mode).
inline VisibilitySettings pixel_mode() {
  VisibilitySettings s;
  s.mode = VisibilityMode::pixel;
  return s;
}

/// make_look_at_camera of a perspective camera.
Camera look_at(Vec3d eye, Vec3d target, int width, int height, double fov_y_deg = 40, Vec3d up = {0, 1, 0});

/// A JSON list of cameras (camera_to_json each), what --cameras reads.
std::string camera_list_json(const std::vector<Camera>& cameras);

/// Points on a regular grid over the rectangle [x0,x1] x [y0,y1] at height z, normal +z or -z.
PointCloud grid_plane(float x0, float x1, float y0, float y1, float z, int nx, int ny, bool normal_up = true);
/// `n` points uniformly on a sphere (deterministic for `seed`), outward normals.
PointCloud random_sphere(Vec3f center, float radius, std::size_t n, std::uint64_t seed = 1);
/// Appends b to a (attributes kept consistent; if either lacks an attribute the result lacks it).
PointCloud concat(const PointCloud& a, const PointCloud& b);

/// The grazing-floor tests' scene: `floor_points` uniform on the floor y = 0 over [-2, 2]^2 (drawn
/// from `floor_seed`, normal +y), then a ball of radius 0.3 standing on it at the origin
/// (random_sphere's `ball_points` from `ball_seed`, those above y = 0.002, outward normals).
struct BallOnAFloor {
  PointCloud cloud;  ///< with normals
  Vec3f centre{0, 0.3f, 0};
  float radius = 0.3f;
  /// Whether point i lies on the floor (its points are exactly at y = 0).
  bool on_floor(std::size_t i) const { return cloud.positions[i].y == 0; }
  /// Truth by construction from `eye`: a floor point is visible unless the segment to the eye
  /// crosses the ball, a ball point when it faces the eye.
  bool visible_from(Vec3d eye, std::size_t i) const;
  /// A mask's counts against that truth, over the points in the camera's image.
  struct Score {
    std::size_t tp = 0, fp = 0, fn = 0;
    std::size_t floor_visible = 0, floor_seen = 0;  ///< the truly visible floor points, and those of them seen
    std::size_t behind_ball = 0, behind_ball_seen = 0;  ///< the floor points the ball hides, and those seen
    double f1() const { return 2.0 * static_cast<double>(tp) / static_cast<double>(2 * tp + fp + fn); }
    double floor_recall() const { return static_cast<double>(floor_seen) / static_cast<double>(floor_visible); }
  };
  Score score(const Camera& camera, std::span<const std::uint8_t> mask) const;
};
BallOnAFloor ball_on_a_floor(std::size_t floor_points, std::uint64_t floor_seed, std::size_t ball_points,
                             std::uint64_t ball_seed);

}  // namespace pointvis::test
