// `pointvis bench`: points per second of each visibility stage (the fast path, compute_visible_mask)
// over cloud sizes, image sizes, thread counts and both modes, on points sampled on the bundled
// dragon and on a synthetic sphere, with the peak memory per point and this machine's memory read
// bandwidth measured in the same run, so the depth pass can be read as a fraction of its bound.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <ostream>
#include <sstream>
#include <thread>

#include "cli.h"
#include "progress.h"

namespace pointvis::cli {
namespace {

struct BenchOptions {
  std::string mesh;  ///< empty: the bundled dragon
  std::string points = "1e4,1e5,1e6,1e7,5e7";
  std::string sizes = "512,1024,2048";
  std::string threads = "1,2";
  std::string modes = "pixel,surface";
  int repeat = 7;
  bool quick = false;
  std::string json_path;
  bool quiet = false;
};

std::vector<double> parse_list(const std::string& option, const std::string& text) {
  std::vector<double> values;
  for (const std::string& item : split(text, ',')) {
    double v = 0;
    if (!to_double(trim(item), &v) || !(v >= 1) || v > 1e9)
      throw UsageError(option + ": '" + item + "' is not a count between 1 and 1e9 (a list like 1e4,1e5)");
    values.push_back(v);
  }
  if (values.empty()) throw UsageError(option + " is empty");
  return values;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// Linux: resident and peak resident memory of this process, in bytes (0 elsewhere).
std::size_t status_bytes(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(field, 0) == 0) {
      std::istringstream s(line.substr(std::string(field).size()));
      std::size_t kb = 0;
      s >> kb;
      return kb * 1024;
    }
  return 0;
}
void reset_peak_memory() {
  std::ofstream clear("/proc/self/clear_refs");
  if (clear) clear << "5";  // resets VmHWM to the current RSS (Linux 4.0+)
}

// Best of five sums over 512 MiB, split over `threads`: the rate a pass that only streams its
// input could reach.
double read_bandwidth(unsigned threads) {
  const std::size_t n = (std::size_t{512} << 20) / sizeof(std::uint64_t);
  std::vector<std::uint64_t> data(n, 1);
  std::atomic<std::uint64_t> sink{0};
  double best = 1e30;
  for (int round = 0; round < 5; ++round) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        const std::size_t b = n * t / threads, e = n * (t + 1) / threads;
        // Eight independent sums, so the loop is bound by memory, not by one addition chain.
        std::uint64_t s[8] = {};
        std::size_t i = b;
        for (; i + 8 <= e; i += 8)
          for (int k = 0; k < 8; ++k) s[k] += data[i + static_cast<std::size_t>(k)];
        for (; i < e; ++i) s[0] += data[i];
        sink += s[0] + s[1] + s[2] + s[3] + s[4] + s[5] + s[6] + s[7];
      });
    for (auto& th : pool) th.join();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return static_cast<double>(n * sizeof(std::uint64_t)) / best / 1e9;
}

struct BenchCloud {
  std::string name;
  PointCloud points;  // in spatial order
  double spacing = 0;
};

BenchCloud prepare(std::string name, const PointCloud& cloud) {
  return {std::move(name), reorder_points(cloud, spatial_order(cloud.positions)), estimate_point_spacing(cloud.positions)};
}

// Points uniformly on a unit sphere with outward normals (deterministic).
PointCloud sphere_points(std::size_t n) {
  PointCloud c;
  c.positions.resize(n);
  c.normals.resize(n);
  std::uint64_t state = 12345;
  auto next = [&state] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const double z = 2 * next() - 1, a = 2 * 3.14159265358979323846 * next(), r = std::sqrt(std::max(0.0, 1 - z * z));
    const Vec3f p{static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)), static_cast<float>(z)};
    c.positions[i] = p;
    c.normals[i] = p;
  }
  return c;
}

int run_bench(const BenchOptions& o, const std::string& exe_path, std::ostream& out, std::ostream& err) {
  std::vector<double> counts = parse_list("--points", o.quick ? "1e4,1e5,1e6" : o.points);
  const std::vector<double> sizes = parse_list("--sizes", o.quick ? "1024" : o.sizes);
  const std::vector<double> thread_counts = parse_list("--threads", o.threads);
  std::vector<VisibilityMode> modes;
  for (const std::string& m : split(o.modes, ',')) {
    if (trim(m) == "pixel") modes.push_back(VisibilityMode::pixel);
    else if (trim(m) == "surface") modes.push_back(VisibilityMode::surface);
    else throw UsageError("--modes: '" + m + "' is not pixel or surface");
  }
  prepare_command_outputs({{o.mesh, "--mesh"}}, {{o.json_path, "--json"}});
  const int repeat = o.quick ? std::min(o.repeat, 5) : o.repeat;

  const std::string mesh_path = o.mesh.empty() ? bundled_models(exe_path).front() : o.mesh;
  const Mesh mesh = read_mesh(mesh_path);
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const double bw1 = read_bandwidth(1), bw_all = read_bandwidth(cores);
  char line[512];
  std::snprintf(line, sizeof line,
                "memory read bandwidth: %.1f GB/s (1 thread), %.1f GB/s (%u threads); a depth pass reading 24 bytes "
                "per point (position + normal) is bound by %.0f M points/s (1 thread), %.0f M points/s (%u)\n",
                bw1, bw_all, cores, bw1 * 1e3 / 24, bw_all * 1e3 / 24, cores);
  out << line;
  nlohmann::json j;
  j["machine"] = {{"cores", cores}, {"read_gb_per_s_1_thread", bw1}, {"read_gb_per_s_all_threads", bw_all}};
  j["mesh"] = mesh_path;
  nlohmann::json rows = nlohmann::json::array();

  out << "\n| cloud | points | image | mode | threads | ms (median) | M points/s | depth pass M points/s | "
         "depth pass / bandwidth bound | window M points/s | surface M points/s | visible | bytes/point held | "
         "peak RSS growth bytes/point |\n"
      << "|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n"
      << std::flush;
  std::sort(counts.begin(), counts.end());
  for (double count : counts) {
    const auto n = static_cast<std::size_t>(count);
    for (int kind = 0; kind < 2; ++kind) {
      reset_peak_memory();
      const std::size_t rss_before = status_bytes("VmRSS:");
      BenchCloud cloud;
      {
        PointCloud raw;
        if (kind == 0) {
          SampleSettings s;
          s.count = n;
          raw = sample_mesh(mesh, s);
        } else {
          raw = sphere_points(n);
        }
        cloud = prepare(kind == 0 ? "dragon-sampled" : "sphere", raw);
      }
      const PointsView points = view(cloud.points);
      std::vector<std::uint8_t> mask(n);
      const Bounds box = bounding_box(cloud.points.positions);
      for (double size : sizes) {
        const int side = static_cast<int>(size);
        const Camera camera = frame_bounds(box.min, box.max, side, side, 40, {0.2, 0.25, 1});
        for (VisibilityMode mode : modes)
          for (double threads : thread_counts) {
            VisibilitySettings s;
            s.mode = mode;
            s.threads = static_cast<int>(threads);
            s.point_spacing = cloud.spacing;
            VisibilityScratch scratch;
            const int reps = n >= 10'000'000 ? std::min(repeat, 3) : repeat;
            std::vector<double> total, depth, window, surface;
            VisibilityStats st = compute_visible_mask(camera, points, s, mask, scratch);  // warm-up, sizes the scratch
            for (int r = 0; r < reps; ++r) {
              st = compute_visible_mask(camera, points, s, mask, scratch);
              total.push_back(st.ms_total);
              depth.push_back(st.ms_depth);
              window.push_back(st.ms_window);
              surface.push_back(st.ms_surface);
            }
            // What this view holds: the cloud and its mask, plus the scratch (per point and per
            // pixel), from the vectors' own sizes; and the process's peak resident growth.
            const double working_set =
                static_cast<double>(n * (sizeof(Vec3f) * (points.has_normals() ? 2 : 1) + 1) + scratch.bytes_held()) /
                static_cast<double>(n);
            const std::size_t hwm = status_bytes("VmHWM:");
            const double peak_per_point = static_cast<double>(hwm - std::min(rss_before, hwm)) / static_cast<double>(n);
            auto rate = [n](double ms) { return ms > 0 ? static_cast<double>(n) / ms / 1e3 : 0.0; };
            const double ms = median(total), depth_rate = rate(median(depth));
            const double bound = (s.threads == 1 ? bw1 : bw_all) * 1e3 / 24;
            char surface_text[32] = "-";
            if (mode == VisibilityMode::surface) std::snprintf(surface_text, sizeof surface_text, "%.1f", rate(median(surface)));
            const std::string surface_rate = surface_text;
            std::snprintf(line, sizeof line, "| %s | %zu | %dx%d | %s | %d | %.3f | %.1f | %.1f | %.2f | %.1f | %s | %zu | %.1f | %.0f |\n",
                          cloud.name.c_str(), n, side, side, visibility_mode_name(mode).c_str(), s.threads, ms, rate(ms),
                          depth_rate, depth_rate / bound, rate(median(window)),
                          surface_rate.c_str(),
                          st.visible, working_set, peak_per_point);
            out << line << std::flush;
            rows.push_back({{"cloud", cloud.name}, {"points", n}, {"image", side}, {"mode", visibility_mode_name(mode)},
                            {"threads", s.threads}, {"repeat", reps}, {"ms_median", ms}, {"ms_depth_median", median(depth)},
                            {"ms_window_median", median(window)}, {"ms_surface_median", median(surface)},
                            {"visible", st.visible}, {"bytes_per_point_held", working_set},
                            {"peak_rss_growth_bytes_per_point", peak_per_point}});
          }
      }
    }
  }
  j["rows"] = std::move(rows);
  if (!o.json_path.empty()) write_json_file(o.json_path, j);
  (void)err;
  return kExitSuccess;
}

}  // namespace

CLI::App* register_bench_command(CLI::App& app, CommandRunner* run, const std::string& exe_path) {
  const auto [cmd, o] = add_command<BenchOptions>(
      app, run, "bench", "Points per second of each visibility stage, and memory bandwidth",
      [exe_path](const BenchOptions& options, std::ostream& out, std::ostream& err) {
        return run_bench(options, exe_path, out, err);
      });
  cmd->add_option("--mesh", o->mesh, "Mesh to sample the points on (default: the bundled dragon)");
  cmd->add_option("--points", o->points, "Cloud sizes, comma-separated")->capture_default_str();
  cmd->add_option("--sizes", o->sizes, "Square image sides, comma-separated")->capture_default_str();
  cmd->add_option("--threads", o->threads, "Thread counts, comma-separated")->capture_default_str();
  cmd->add_option("--modes", o->modes, "pixel, surface or both")->capture_default_str();
  cmd->add_option("--repeat", o->repeat, "Timed runs per configuration (median reported; 3 from 1e7 points)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_flag("--quick", o->quick, "1e4..1e6 points at 1024x1024 only, 5 runs each");
  cmd->add_option("--json", o->json_path, "Also write the table as JSON");
  return cmd;
}

}  // namespace pointvis::cli
