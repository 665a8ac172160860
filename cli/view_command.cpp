// `pointvis view`: the browser viewer (pointvis/viewer.h). Reads the files, then either serves the
// page on a local port until interrupted or writes a static copy with --export.
#include <CLI/CLI.hpp>
#include <exception>
#include <iomanip>
#include <memory>
#include <ostream>
#include <thread>

#include "cli.h"
#include "pointvis/viewer.h"

namespace pointvis::cli {
namespace {

struct ViewOptions {
  ViewerSources sources;
  ViewerServerSettings server;
  std::string export_dir;
  bool no_estimate_normals = false;
  bool no_measure_noise = false;
  bool quiet = false;
};

int run_view(ViewOptions o, std::ostream& out, std::ostream& err) {
  o.sources.estimate_normals = !o.no_estimate_normals;
  o.sources.measure_noise = !o.no_measure_noise;
  if (!o.export_dir.empty()) {
    prepare_command_outputs({{o.sources.cloud_path, "CLOUD"}, {o.sources.mask_path, "--mask"},
                             {o.sources.view_count_path, "--view-count"}},
                            {}, {{o.export_dir, "--export"}});
    const ViewerScene scene = load_viewer_scene(o.sources);
    if (!o.quiet)
      for (const std::string& note : scene.notes) err << "pointvis: note: " << note << "\n";
    export_viewer(scene, o.export_dir);
    if (!o.quiet)
      out << o.sources.cloud_path << ": " << scene.positions.size() << " points, " << scene.cameras.size()
          << " cameras; open " << o.export_dir << "/index.html (static: no live visibility)\n";
    return kExitSuccess;
  }
  // The server answers at once and the page draws each stage as it is published (a coarse level
  // as soon as the cloud is read); a preparation that fails stops the server and fails the command.
  ViewerSceneSlot slot;
  ViewerServer server(slot, o.server);
  if (!is_loopback_host(o.server.host))
    err << "pointvis: warning: listening on " << o.server.host
        << ", so other machines can reach the page and the cloud; the default, 127.0.0.1, keeps it on this one\n";
  out << "pointvis view: open " << server.url() << " (Ctrl-C stops); reading " << o.sources.cloud_path << std::endl;
  std::exception_ptr failure;
  std::thread prepare([&] {
    try {
      load_viewer_scene_in_steps(o.sources, slot);
      const std::shared_ptr<const ViewerScene> scene = slot.scene();
      if (!o.quiet)
        for (const std::string& note : scene->notes) err << "pointvis: note: " << note << "\n";
      out << o.sources.cloud_path << ": " << scene->input_points << " points, " << scene->cameras.size()
          << " cameras, ready in " << std::fixed << std::setprecision(1) << scene->ms_prepared / 1000 << " s"
          << std::defaultfloat << std::endl;
    } catch (const std::exception& e) {
      failure = std::current_exception();
      slot.fail(e.what());
      server.stop();
    } catch (...) {
      failure = std::current_exception();
      slot.fail("unknown error");
      server.stop();
    }
  });
  server.run();
  prepare.join();
  if (failure) std::rethrow_exception(failure);
  return kExitSuccess;
}

}  // namespace

CLI::App* register_view_command(CLI::App& app, CommandRunner* run) {
  const auto [cmd, o] = add_command<ViewOptions>(
      app, run, "view",
      "Open a cloud in the browser: orbit it, see its cameras and masks, and its visibility live as you move", run_view);
  cmd->add_option("CLOUD", o->sources.cloud_path, "Point cloud or mesh (.ply, .las, .pcd, .xyz, ...)")->required();
  cmd->add_option("--mask", o->sources.mask_path, "A mask to colour by: text (one 0/1 per point) or .bits");
  cmd->add_option("--masks", o->sources.masks_dir,
                  "A `pointvis visible --out-dir` folder: its cameras (views.json) and their masks");
  cmd->add_option("--view-count", o->sources.view_count_path,
                  "Views per point to colour by: text (one count per line) or the .ply of `visible --view-count`");
  cmd->add_option("--cameras", o->sources.cameras_path, "Camera JSON list, drawn as frusta");
  cmd->add_option("--colmap", o->sources.colmap_dir, "COLMAP text model whose images are drawn as frusta");
  cmd->add_option("--up", o->sources.up, "World up for orbiting: auto (z for .las, else y), x, y, z, -x, -y, -z")
      ->capture_default_str();
  cmd->add_option("--port", o->server.port, "Port to listen on (0: a free one)")->check(CLI::Range(0, 65535))
      ->capture_default_str();
  cmd->add_option("--host", o->server.host, "Address to listen on; other than 127.0.0.1 exposes the cloud to the network")
      ->capture_default_str();
  cmd->add_option("--export", o->export_dir,
                  "Write a static folder (index.html + data) that opens without a server, instead of serving");
  cmd->add_option("--threads", o->sources.threads, "Live-visibility threads (0: all cores)")->check(CLI::Range(0, 1024))
      ->capture_default_str();
  add_no_estimate_normals(cmd, &o->no_estimate_normals);
  add_no_measure_noise(cmd, &o->no_measure_noise);
  cmd->add_flag("-q,--quiet", o->quiet, "No notes");
  return cmd;
}

}  // namespace pointvis::cli
