// The browser viewer behind `pointvis view` (issue 15): a cloud prepared once for the page, the
// request handlers of its small HTTP API as plain functions (testable without a socket), the
// server loop around them, and the static export.
//
// This header belongs to the separate library target `pointvis::viewer` (src/viewer/), which adds
// cpp-httplib; the core `pointvis::pointvis` library does not depend on it, and pointvis.h does
// not include this file.
//
// Orders. The page receives the points in *progressive order* (progressive_order below): the
// first chunk is a subsample spread over the whole cloud, every later chunk makes it denser, so a
// page shows the whole shape after the first chunk of a 10M-point cloud. Every per-point array the
// server sends (positions, colours, normals, scalars, bit masks) is in that order; files given on
// the command line (masks, view counts) are in the cloud file's order and are permuted once.
//
// Bit masks on the wire: ceil(N / 8) bytes; point j is bit (j % 8) of byte j / 8, least
// significant bit first (the packing of `pointvis visible --out-dir`'s .bits files).
//
// Cameras on the wire: the camera JSON of camera.h (OpenCV frame, +z forward, +y down; pixel
// (i, j) covers [i, i+1) x [j, j+1)), so "save camera" on the page writes a file every command
// reads with --camera.
//
// Safety: the handlers read no file named by a request. Every route is a fixed path or a fixed
// path with decimal indices checked against the scene; bodies are limited to
// kMaxViewerRequestBytes; a malformed request gets a 400 (bad body, bad camera) or 404 (unknown
// route, index out of range) naming what was expected, never an exception out of the handler.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/error.h"
#include "pointvis/eval.h"
#include "pointvis/point_cloud.h"
#include "pointvis/visibility.h"

namespace pointvis {

// ---- Progressive order ----------------------------------------------------------------------------

/// A permutation of the points in levels, coarse first: `order[j]` is the input index of the j-th
/// point sent; level l is [level_begin[l], level_begin[l+1]).
/// Built from the spatial (Morton) order S of the points: with stride s = 2^L, the smallest power
/// of two that makes N / s <= `first_level_points`, level 0 is S[0], S[s], S[2s], ... and level
/// l >= 1 the S[i] whose index i has its lowest set bit at position L - l. So the first m levels
/// together are every 2^(L-m+1)-th point along the Morton curve, a subsample stratified over the
/// bounding box, and each level is in Morton order (which keeps the visibility passes cache
/// friendly when they run over the points in this order). Level sizes double after the first two.
struct ProgressiveOrder {
  std::vector<std::uint32_t> order;
  std::vector<std::size_t> level_begin;  ///< levels + 1 offsets; {0} for no points
};
/// Throws Error(bad_argument) for first_level_points == 0.
ProgressiveOrder progressive_order(std::span<const Vec3f> positions, std::size_t first_level_points = 65536);

// ---- The scene -------------------------------------------------------------------------------------

/// A camera of --cameras / --colmap / --masks, with its mask file when one was given.
struct ViewerCamera {
  std::string name;       ///< COLMAP image name, or "camera K"
  Camera camera;
  std::string mask_path;  ///< --masks DIR: this view's mask file (.bits or text), empty otherwise
};

/// A per-point number the page can colour by (a PLY property, the view count), in progressive order.
struct ViewerScalar {
  std::string name;
  std::vector<float> values;
  double min = 0, max = 0;  ///< over the finite values; 0, 0 when there are none
};

/// Everything the page shows, in progressive order, prepared once by make_viewer_scene.
struct ViewerScene {
  std::string name;                      ///< shown on the page (the cloud's file name, no folder)
  std::size_t input_points = 0;
  std::vector<std::uint32_t> order;      ///< progressive position j = input point order[j]
  std::vector<std::size_t> chunk_begin;  ///< chunks sent one request each: levels split at kMaxChunkPoints
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;            ///< the cloud's, or estimated (normals_estimated); may be empty
  bool normals_estimated = false;
  std::vector<Rgb8> colors;              ///< empty when the cloud has none
  std::vector<ViewerScalar> scalars;
  std::vector<std::uint8_t> given_mask;  ///< --mask, one 0/1 per point; empty when not given
  std::vector<ViewerCamera> cameras;
  Vec3d up{0, 1, 0};                     ///< the world's up for orbiting (unit)
  double point_spacing = 0;              ///< median nearest-neighbour spacing (estimate_point_spacing)
  Bounds bounds{};
  /// The live-visibility operator: `pointvis visible`'s default (surface mode, spacing set).
  VisibilitySettings settings;
  std::vector<std::string> notes;        ///< what was estimated or skipped, for the log
};

inline constexpr std::size_t kMaxChunkPoints = std::size_t{1} << 20;

/// What `pointvis view` was given. Paths empty = not given.
struct ViewerSources {
  std::string cloud_path;
  std::string mask_path;        ///< one mask for the cloud: text (one 0/1 per line) or .bits
  std::string masks_dir;        ///< `pointvis visible --out-dir` output: views.json + one mask per view
  std::string view_count_path;  ///< text (one count per line) or a .ply with a view_count property
  std::string cameras_path;     ///< camera JSON list
  std::string colmap_dir;       ///< COLMAP text model
  /// "auto", "x", "y", "z" (or with a sign: "-z"). auto: +z for .las/.laz files (LiDAR
  /// convention), +y otherwise (the bundled models, photogrammetry exports).
  std::string up = "auto";
  bool estimate_normals = true;  ///< for a cloud without normals (as `pointvis visible`)
  int threads = 0;               ///< live visibility worker threads, 0 = all cores
  std::size_t first_level_points = 65536;
};

/// Reads every file of `sources` and prepares the scene. The cameras are those of --cameras then
/// --colmap (as `pointvis visible` takes them); with neither, those of --masks DIR/views.json.
/// With both, views.json must list as many views (its masks then belong to those cameras). Throws
/// Error(bad_input) naming the file and what was expected (a mask or count of the wrong length, a
/// views.json entry naming a file outside DIR), Error(bad_argument) for a bad `up`.
ViewerScene load_viewer_scene(const ViewerSources& sources);

/// The preparation load_viewer_scene does after reading: progressive order, spacing, normals
/// (estimated and oriented toward `cameras` when the cloud has none and `estimate_normals`), masks
/// and scalars permuted. `given_mask` and `view_count`: empty or one per input point.
ViewerScene make_viewer_scene(const PointCloud& cloud, std::vector<ViewerCamera> cameras,
                              std::span<const std::uint8_t> given_mask, std::span<const std::uint32_t> view_count,
                              const ViewerSources& sources);

// pack_mask_bits / unpack_mask_bits: eval.h (the mask files every command reads and writes).

// ---- Requests -------------------------------------------------------------------------------------

inline constexpr std::size_t kMaxViewerRequestBytes = 64 * 1024;
/// Largest live-visibility image side: a browser window of a 4K screen at device resolution.
inline constexpr int kMaxLiveImageSide = 4096;

struct ViewerRequest {
  std::string method;  ///< "GET" or "POST"
  std::string path;    ///< without the query string
  std::string body;
};

struct ViewerResponse {
  int status = 200;
  std::string content_type = "application/octet-stream";
  std::string body;
  std::map<std::string, std::string> headers;  ///< extra headers (timings, counts)
};

/// The camera a page sent: camera JSON (camera.h) of at most kMaxViewerRequestBytes, with width and
/// height at most kMaxLiveImageSide. Throws Error(bad_input) naming "request body" and what was
/// expected otherwise.
Camera parse_viewer_camera(const std::string& body);

/// Mutable per-server state: the visibility workspace, reused by every request, one request at a
/// time (its mutex). Separate scratches for the page's camera and for the scene's cameras so that
/// alternating image sizes do not reallocate the per-pixel buffers.
struct ViewerWorkspace {
  std::mutex mutex;
  VisibilityScratch live_scratch, camera_scratch;
  std::vector<std::uint8_t> mask;
};

/// The answer to one request. Routes (GET unless said):
///   /  /index.html  /viewer.js  /viewer.css      the page (viewer_assets)
///   /api/scene                                   JSON: counts, chunks, bounds, spacing, up,
///                                                attributes, scalars, cameras, masks
///   /api/points/K/positions|colors|normals       chunk K: float32 x,y,z | uint8 r,g,b | int8 nx,ny,nz
///                                                (normal * 127, rounded), little-endian
///   /api/scalars/K                               scalar K, float32 per point
///   /api/mask                                    the --mask, bits
///   /api/cameras/K/mask                          camera K's mask, bits: its --masks file, else computed
///   POST /api/visibility                         body: camera JSON; answer: bits, with headers
///                                                X-Pointvis-Ms (compute_visible_mask's ms_total),
///                                                X-Pointvis-Visible (count)
/// Never throws for a bad request: 400 / 404 / 405 / 413 with a text body saying what was expected.
ViewerResponse handle_viewer_request(const ViewerScene& scene, ViewerWorkspace& workspace,
                                     const ViewerRequest& request);

/// The scene's description served as /api/scene (and written by the export).
std::string viewer_scene_json(const ViewerScene& scene, bool live_visibility);

// ---- Assets ---------------------------------------------------------------------------------------

/// The page's files, compiled into the library from viewer/web/ (so an installed binary needs no
/// data folder): path (as served, e.g. "/viewer.js"), MIME type, bytes.
struct ViewerAsset {
  const char* path;
  const char* content_type;
  std::span<const unsigned char> data;
};
std::span<const ViewerAsset> viewer_assets();

// ---- Server ---------------------------------------------------------------------------------------

struct ViewerServerSettings {
  std::string host = "127.0.0.1";
  int port = 0;  ///< 0 = a free port chosen by the system
  /// How long a connection may take to send its request (a stalled client holds a worker thread).
  double read_timeout_s = 5;
};

/// cpp-httplib's server around handle_viewer_request. Binds in the constructor (Error(bad_argument)
/// when the address cannot be bound), serves in run() until stop() (callable from any thread).
class ViewerServer {
 public:
  ViewerServer(const ViewerScene& scene, const ViewerServerSettings& settings);
  ~ViewerServer();
  ViewerServer(const ViewerServer&) = delete;
  ViewerServer& operator=(const ViewerServer&) = delete;
  int port() const;
  /// "http://HOST:PORT/" (IPv6 hosts in brackets).
  std::string url() const;
  /// Blocks, serving requests, until stop().
  void run();
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// True for addresses only this machine can reach: 127.0.0.0/8, ::1, "localhost".
bool is_loopback_host(const std::string& host);

// ---- Static export --------------------------------------------------------------------------------

/// Writes a folder that opens from the file system without a server: index.html (the page's code
/// and style inlined), data/*.js (the scene, every chunk and array as base64 in script files, which
/// file:// pages may load where fetch() is refused), and the masks of the scene's cameras computed
/// now (the export has no live visibility). Creates `dir` when missing; refuses a folder that holds
/// anything but an earlier export (Error(write_failed)). Every file is written atomically.
void export_viewer(const ViewerScene& scene, const std::string& dir);

}  // namespace pointvis
