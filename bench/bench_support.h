// Fixtures shared by the benchmark files.
#pragma once

#include "pointvis/point_cloud.h"

namespace pointvis::bench {

/// A million points sampled on the bundled dragon (sample_mesh's defaults: area-uniform, face
/// normals), made on first use and kept for the process: the cloud most benchmarks time, built
/// once however many of them run.
const PointCloud& dragon_1m();

}  // namespace pointvis::bench
