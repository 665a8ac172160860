// `pointvis sample`: a mesh's vertices, or area-uniform samples of its surface, as a point cloud.
#include <ostream>

#include "cli.h"

namespace pointvis::cli {

int run_sample(const SampleOptions& o, std::ostream& out, std::ostream&) {
  if (o.vertices == o.count_given)
    throw UsageError("give exactly one of --vertices (the mesh's vertices) or -n N (N surface samples)");
  if (o.count_given && o.count == 0) throw UsageError("-n expects a positive number of points; got 0");
  prepare_command_outputs({{o.mesh, "MESH"}}, {{o.output, "-o"}});

  Mesh mesh = read_mesh(o.mesh);
  PointCloud cloud;
  if (o.vertices) {
    cloud = mesh_vertices_to_points(mesh);
  } else {
    SampleSettings settings;
    settings.count = o.count;
    settings.seed = o.seed;
    settings.normals = o.normals;
    cloud = sample_mesh(mesh, settings);
  }
  write_point_cloud(o.output, cloud);
  if (!o.quiet)
    out << o.mesh << ": " << mesh.positions.size() << " vertices, " << mesh.triangles.size() << " triangles -> "
        << cloud.size() << " points in " << o.output << "\n";
  return kExitSuccess;
}

}  // namespace pointvis::cli
