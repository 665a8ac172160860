// Area-uniform points on a triangle mesh: a way to make clouds of any density from the paper's
// meshes (section 2.2 takes its points from polygon meshes; it used the vertices, see
// mesh_vertices_to_points). Deterministic per seed on every platform: own PRNG, own mapping to
// [0, 1), and only correctly rounded operations (+ - * / sqrt) between the random bits and the
// output, so the same seed gives the same floats everywhere.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/sample.h"
#include "core/parallel_for.h"

namespace pointvis {
namespace {

// xoshiro256** (Blackman & Vigna), seeded through splitmix64 so that any 64-bit seed, 0 included,
// gives a well-mixed non-zero state.
class Xoshiro256 {
 public:
  explicit Xoshiro256(std::uint64_t seed) {
    for (auto& word : state_) word = splitmix64(seed);
  }

  std::uint64_t next() {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }

  /// Uniform in [0, 1): the top 53 bits as a double, exactly representable.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t splitmix64(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }

  std::uint64_t state_[4]{};
};

Vec3d twice_area_normal(const Mesh& mesh, const std::array<std::uint32_t, 3>& tri) {
  const Vec3d a = to_double(mesh.positions[tri[0]]);
  return cross(to_double(mesh.positions[tri[1]]) - a, to_double(mesh.positions[tri[2]]) - a);
}

std::uint8_t blend_channel(double wa, std::uint8_t a, double wb, std::uint8_t b, double wc, std::uint8_t c) {
  const double v = wa * a + wb * b + wc * c;
  return static_cast<std::uint8_t>(std::clamp(std::floor(v + 0.5), 0.0, 255.0));
}

// What every point needs, worked out once: the cumulative areas and the vertex normals.
struct Sampler {
  const Mesh& mesh;
  std::vector<double> cumulative;  // cumulative[t] = total area of triangles 0..t (times two)
  double total = 0;
  bool interpolate_normals = false;
  std::vector<Vec3f> vertex_normals;
  bool has_colors = false;

  // After validate_mesh.
  Sampler(const Mesh& m, const SampleSettings& settings) : mesh(m) {
    // A triangle of zero area adds a step of zero width, which the search below never lands in.
    cumulative.resize(mesh.triangles.size());
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      total += length(twice_area_normal(mesh, mesh.triangles[t]));
      cumulative[t] = total;
    }
    if (!std::isfinite(total))
      throw_bad_input(in_file("<mesh>"), "surface area is not finite; expected finite vertex positions");
    if (!(total > 0))
      throw_bad_input(in_file("<mesh>"), std::to_string(mesh.triangles.size()) +
                                           " triangles of total area 0; expected a triangle of positive area");
    interpolate_normals = settings.normals == SampleNormals::interpolated;
    if (interpolate_normals) vertex_normals = mesh.normals.empty() ? area_weighted_vertex_normals(mesh) : mesh.normals;
    has_colors = !mesh.colors.empty();
  }

  // Point i of cloud from its three draws.
  void point(double pick_draw, double r1, double r2, PointCloud& cloud, std::size_t i) const {
    const double pick = pick_draw * total;
    const auto found = std::upper_bound(cumulative.begin(), cumulative.end(), pick);
    // pick < total, but guard against total rounding onto the last step's edge.
    const std::size_t t =
        found == cumulative.end() ? cumulative.size() - 1 : static_cast<std::size_t>(found - cumulative.begin());
    const auto& tri = mesh.triangles[t];

    // Uniform over the triangle: sqrt(r1) makes the density along the a->(b,c) axis linear.
    const double s = std::sqrt(r1);
    const double wa = 1 - s;
    const double wb = s * (1 - r2);
    const double wc = s * r2;
    const Vec3d a = to_double(mesh.positions[tri[0]]);
    const Vec3d b = to_double(mesh.positions[tri[1]]);
    const Vec3d c = to_double(mesh.positions[tri[2]]);
    cloud.positions[i] = to_float(a * wa + b * wb + c * wc);

    if (!cloud.normals.empty()) {
      const Vec3d face_normal = normalize(twice_area_normal(mesh, tri));
      Vec3d normal = face_normal;
      if (interpolate_normals) {
        const Vec3d blended = to_double(vertex_normals[tri[0]]) * wa + to_double(vertex_normals[tri[1]]) * wb +
                              to_double(vertex_normals[tri[2]]) * wc;
        // Opposed corner normals can cancel; the face normal is then the only sensible direction.
        const Vec3d unit = normalize(blended);
        if (is_finite(unit) && (unit.x != 0 || unit.y != 0 || unit.z != 0)) normal = unit;
      }
      cloud.normals[i] = to_float(normal);
    }

    if (has_colors) {
      const Rgb8 ca = mesh.colors[tri[0]], cb = mesh.colors[tri[1]], cc = mesh.colors[tri[2]];
      cloud.colors[i] = {blend_channel(wa, ca.r, wb, cb.r, wc, cc.r), blend_channel(wa, ca.g, wb, cb.g, wc, cc.g),
                         blend_channel(wa, ca.b, wb, cb.b, wc, cc.b)};
    }
  }
};

}  // namespace

namespace {

// The points in chunks into `chunk`, handed to on_chunk(first, chunk), which may take them.
template <class OnChunk>
void generate(const Mesh& mesh, const SampleSettings& settings, std::size_t chunk_points, bool with_normals, int threads,
              OnChunk&& on_chunk) {
  validate_mesh(mesh);
  if (settings.count == 0) return;
  const Sampler sampler(mesh, settings);
  Xoshiro256 rng(settings.seed);
  PointCloud chunk;
  std::vector<double> draws;
  for (std::uint64_t first = 0; first < settings.count;) {
    const std::size_t m = static_cast<std::size_t>(std::min<std::uint64_t>(chunk_points, settings.count - first));
    // Three draws per point, always in this order, so that point i depends only on the seed; drawn
    // here in order, the points are then made on any number of threads.
    draws.resize(3 * m);
    for (double& d : draws) d = rng.uniform();
    chunk.positions.resize(m);
    chunk.normals.resize(with_normals ? m : 0);
    chunk.colors.resize(sampler.has_colors ? m : 0);
    parallel_ranges(m, threads, 4096, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) sampler.point(draws[3 * i], draws[3 * i + 1], draws[3 * i + 2], chunk, i);
    });
    on_chunk(first, chunk);
    first += m;
  }
}

}  // namespace

void sample_mesh_chunks(const Mesh& mesh, const SampleSettings& settings, std::size_t chunk_points,
                        const std::function<void(std::uint64_t first, const PointCloud& chunk)>& on_chunk,
                        bool with_normals, int threads) {
  if (chunk_points == 0) throw_bad_argument("sample_mesh_chunks: chunk_points must be at least 1");
  if (threads < 0 || threads > 1024) throw_bad_argument("sample_mesh_chunks: threads must be 0 (all cores) to 1024");
  generate(mesh, settings, chunk_points, with_normals, threads,
           [&](std::uint64_t first, PointCloud& chunk) { on_chunk(first, chunk); });
}

PointCloud sample_mesh(const Mesh& mesh, const SampleSettings& settings) {
  PointCloud cloud;
  generate(mesh, settings, std::max<std::size_t>(1, settings.count), true, 1,
           [&](std::uint64_t, PointCloud& chunk) { cloud = std::move(chunk); });
  return cloud;
}

}  // namespace pointvis
