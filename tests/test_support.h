// Helpers shared by the tests: temporary folders, data paths, small synthetic scenes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "pointvis/point_cloud.h"

namespace pointvis::test {

/// A fresh empty folder under the system temp dir, removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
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

/// Runs a shell command, returns its exit status (0..255) and fills `output` with stdout+stderr.
int run_command(const std::string& command, std::string* output = nullptr);
/// `s` as one POSIX shell word (single quotes, embedded ones escaped).
std::string shell_quote(const std::string& s);
/// Runs `pointvis ARGS` (the built binary, cli_path()) as run_command does.
int pointvis_cli(const std::string& args, std::string* output = nullptr);

/// Points on a regular grid over the rectangle [x0,x1] x [y0,y1] at height z, normal +z or -z.
PointCloud grid_plane(float x0, float x1, float y0, float y1, float z, int nx, int ny, bool normal_up = true);
/// `n` points uniformly on a sphere (deterministic for `seed`), outward normals.
PointCloud random_sphere(Vec3f center, float radius, std::size_t n, std::uint64_t seed = 1);
/// Appends b to a (attributes kept consistent; if either lacks an attribute the result lacks it).
PointCloud concat(const PointCloud& a, const PointCloud& b);

}  // namespace pointvis::test
