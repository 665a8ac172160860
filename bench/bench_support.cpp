// Fixtures shared by the benchmark files (bench_support.h).
#include "bench_support.h"

#include <string>

#include "pointvis/io.h"
#include "pointvis/sample.h"

namespace pointvis::bench {

const PointCloud& dragon_1m() {
  static const PointCloud cloud = [] {
    const Mesh mesh = read_mesh(std::string(POINTVIS_DATA_DIR) + "/dragon_res2.ply");
    SampleSettings s;
    s.count = 1'000'000;
    return sample_mesh(mesh, s);
  }();
  return cloud;
}

}  // namespace pointvis::bench
