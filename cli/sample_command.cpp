// `pointvis sample`: a mesh's vertices, or area-uniform samples of its surface, as a point cloud.
#include <ostream>

#include "cli.h"

namespace pointvis::cli {

int run_sample(const SampleOptions& o, std::ostream& out, std::ostream&) {
  if (o.vertices == o.count_given)
    throw UsageError("give exactly one of --vertices (the mesh's vertices) or -n N (N surface samples)");
  if (o.count_given && o.count == 0) throw UsageError("-n expects a positive number of points; got 0");
  prepare_command_outputs({{o.mesh, "MESH"}}, {{o.output, "-o"}});

  if (o.no_normals && o.vertices) throw UsageError("--no-normals goes with -n N (surface samples)");
  const bool streamed = o.count_given && lower_extension(o.output) == ".ply";
  if (o.count_given && !streamed && o.count > kMaxSampleCount)
    throw UsageError("-n " + std::to_string(o.count) + " for " + o.output + ": a " + lower_extension(o.output) +
                     " file is written from memory, which holds at most " + std::to_string(kMaxSampleCount) +
                     " points; write a .ply (streamed as the points are made) for more");
  Mesh mesh = read_mesh(o.mesh);
  if (streamed) {
    // Streamed to the file chunk by chunk, so any count fits in memory (issue 14's 10^9 points).
    SampleSettings settings;
    settings.count = o.count;
    settings.seed = o.seed;
    settings.normals = o.normals;
    SampleFileOptions file;
    file.normals = !o.no_normals;
    sample_mesh_to_ply(mesh, settings, o.output, file);
    if (!o.quiet)
      out << o.mesh << ": " << mesh.positions.size() << " vertices, " << mesh.triangles.size() << " triangles -> "
          << o.count << " points in " << o.output << "\n";
    return kExitSuccess;
  }
  PointCloud cloud;
  if (o.vertices) {
    cloud = mesh_vertices_to_points(mesh);
  } else {
    SampleSettings settings;
    settings.count = o.count;
    settings.seed = o.seed;
    settings.normals = o.normals;
    cloud = sample_mesh(mesh, settings);
    if (o.no_normals) cloud.normals.clear();
  }
  write_point_cloud(o.output, cloud);
  if (!o.quiet)
    out << o.mesh << ": " << mesh.positions.size() << " vertices, " << mesh.triangles.size() << " triangles -> "
        << cloud.size() << " points in " << o.output << "\n";
  return kExitSuccess;
}

}  // namespace pointvis::cli
