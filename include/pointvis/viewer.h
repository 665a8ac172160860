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
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/error.h"
#include "pointvis/eval.h"
#include "pointvis/normals.h"
#include "pointvis/point_cloud.h"
#include "pointvis/visibility.h"

namespace pointvis {

// ---- Progressive order ----------------------------------------------------------------------------

/// A permutation of the points in levels, coarse first: `order[j]` is the input index of the j-th
/// point sent; level l is [level_begin[l], level_begin[l+1]).
/// Level 0 is progressive_first_level: every s-th point of the input, s = ceil(N /
/// first_level_points), in their Morton order. It needs no sort of the whole cloud, so a server
/// shows it while the rest is still being ordered. As a subsample it is as good as the file's
/// order: uniform along a scan, a random sample of a shuffled file. The other points follow in
/// the spatial (Morton) order S of their own: with stride 2^L, the smallest power of two that
/// makes their count / 2^L <= `first_level_points`, level 1 is S[0], S[2^L], S[2 * 2^L], ... and
/// level l >= 2 the S[i] whose index i has its lowest set bit at position L - l + 1. So every
/// prefix of levels is a subsample spread over the bounding box, and each level is in Morton
/// order (which keeps the visibility passes cache friendly when they run over the points in this
/// order). Level sizes double after the first three. N <= first_level_points: one level.
struct ProgressiveOrder {
  std::vector<std::uint32_t> order;
  std::vector<std::size_t> level_begin;  ///< levels + 1 offsets; {0} for no points
};
/// Level 0's stride: it holds every s-th point of the input, s = ceil(N / first_level_points) (1
/// for N = 0). Throws Error(bad_argument) for first_level_points == 0.
std::size_t first_level_stride(std::size_t n, std::size_t first_level_points);

/// Level 0 of progressive_order alone (ceil(N / ceil(N / first_level_points)) points), at the cost
/// of a sort of those points only. Throws Error(bad_argument) for first_level_points == 0.
std::vector<std::uint32_t> progressive_first_level(std::span<const Vec3f> positions,
                                                   std::size_t first_level_points = 65536);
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

/// How far the preparation of a scene has got (make_viewer_scene's on_stage, ViewerSceneSlot).
enum class ViewerStage {
  coarse,    ///< level 0 only (chunk 0: positions, colours), bounds, spacing, up, cameras
  points,    ///< every chunk's positions and colours, scalars and masks; no normals yet
  complete,  ///< everything: normals, and the settings live visibility and camera masks use
};

/// Everything the page shows, in progressive order, prepared once by make_viewer_scene. Before the
/// complete stage the arrays hold what that stage has (ViewerStage): `positions`, `order` and
/// `colors` one entry per point of chunk_begin's chunks, which are the final scene's first ones.
struct ViewerScene {
  ViewerStage stage = ViewerStage::complete;
  double ms_prepared = 0;                ///< from the start of the preparation to this stage
  double ms_read = 0;                    ///< of which reading the files (load_viewer_scene_in_steps)
  std::string name;                      ///< shown on the page (the cloud's file name, no folder)
  std::size_t input_points = 0;          ///< the whole cloud's count, in every stage
  std::vector<std::uint32_t> order;      ///< progressive position j = input point order[j]
  std::vector<std::size_t> chunk_begin;  ///< chunks sent one request each: levels split at kMaxChunkPoints
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;            ///< the cloud's, or estimated (normals_estimated); may be empty
  bool normals_estimated = false;
  std::vector<Rgb8> colors;              ///< empty when the cloud has none
  std::vector<ViewerScalar> scalars;
  std::vector<std::uint8_t> given_mask;  ///< --mask, one 0/1 per point; empty when not given
  /// In the frame of `positions` (the cloud's local frame): cameras given in world coordinates
  /// (every camera file) are moved into it by make_viewer_scene (in_local_frame), and the page's
  /// cameras are in it too.
  std::vector<ViewerCamera> cameras;
  /// The cloud's origin (PointCloud::origin): world = positions + origin. The page shows it and
  /// adds it to a camera it exports.
  Vec3d origin{};
  Vec3d up{0, 1, 0};                     ///< the world's up for orbiting (unit)
  double point_spacing = 0;              ///< median nearest-neighbour spacing (estimate_point_spacing)
  Bounds bounds{};
  /// The live-visibility operator: `pointvis visible`'s default (surface mode, spacing set).
  VisibilitySettings settings;
  /// Where the normals were estimated (normals_estimated): the estimate as the pipeline made it,
  /// and the positions in file order it was made on, so that live visibility and computed camera
  /// masks run `pointvis visible`'s per-view rules on it (compute_visible_masks with
  /// normals_estimate: each view turns the patches by its own votes, the tolerance follows the
  /// cloud's thickness and spacing, noisy clouds run on their moved positions) and give its masks.
  /// Else null and empty: the masks come from `normals` and `positions` directly.
  /// A cloud with normals that is noisy (VisibleMasksSettings::noise_follows_cloud) keeps the
  /// estimate's measures here too, with its own normals in file order in `input_normals`.
  std::shared_ptr<const CloudNormals> normals_estimate;
  std::vector<Vec3f> input_positions;
  std::vector<Vec3f> input_normals;  ///< the cloud's own, in file order, where normals_estimate measures a noisy cloud
  /// With the cloud's own normals, sampled unevenly: each point's spacing (in `positions`' order),
  /// as `pointvis visible` works it out (VisibleMasksSettings::spacing_follows_density), which
  /// live visibility gives `settings` as point_spacings. Else null.
  std::shared_ptr<const std::vector<float>> point_spacings;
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
  /// For a cloud with normals: measured as one without where noisy (VisibleMasksSettings::
  /// noise_follows_cloud, as `pointvis visible`); false takes it as given.
  bool measure_noise = true;
  int threads = 0;               ///< live visibility worker threads, 0 = all cores
  std::size_t first_level_points = 65536;
};

/// Reads every file of `sources` and prepares the scene. The cameras are those of --cameras then
/// --colmap (as `pointvis visible` takes them); with neither, those of --masks DIR/views.json.
/// With both, views.json must list as many views (its masks then belong to those cameras). Throws
/// Error(bad_input) naming the file and what was expected (a mask or count of the wrong length, a
/// views.json entry naming a file outside DIR), Error(bad_argument) for a bad `up`.
ViewerScene load_viewer_scene(const ViewerSources& sources);

/// The preparation load_viewer_scene does after reading: the cameras, which are in world
/// coordinates, moved into the cloud's local frame (ViewerScene::cameras); progressive order, spacing, normals
/// (normals_for_visibility: the cloud's own, or estimated and turned toward `cameras` when it has
/// none and `estimate_normals`), masks and scalars permuted. `given_mask` and `view_count`: empty
/// or one per input point. `on_stage`, when given, sees the scene as it stands after the coarse
/// stage and, when normals are estimated, after the points stage (before the normals, the slow
/// part); the complete scene is the one returned. Throws before on_stage is called for inputs of
/// the wrong length (Error(bad_argument)) or a cloud that validate_point_cloud refuses.
ViewerScene make_viewer_scene(const PointCloud& cloud, std::vector<ViewerCamera> cameras,
                              std::span<const std::uint8_t> given_mask, std::span<const std::uint32_t> view_count,
                              const ViewerSources& sources,
                              const std::function<void(const ViewerScene&)>& on_stage = {});

/// The coarse stage straight from the file, before the whole of it is read: the points
/// progressive_first_level picks (every s-th record, s = ceil(N / first_level_points)) read one by
/// one from a file with fixed-size records (binary PLY, LAS), so that the page shows a large cloud
/// after first_level_points small reads rather than after the whole file. Positions only (colours
/// come with the points stage), in the frame of the reader's origin (PointFileInfo::origin: for LAS
/// the header's bounds; the whole-file read may choose another where those are wrong, and the page
/// then reloads what it drew). nullopt where it would not help or cannot be done: text formats,
/// fewer than 16 x first_level_points points, a file or camera the reads or checks fail on (the
/// whole preparation then says why). Throws Error(bad_argument) for first_level_points == 0.
std::optional<ViewerScene> coarse_viewer_scene_from_file(const ViewerSources& sources,
                                                         std::vector<ViewerCamera> cameras);

/// The scene a server answers from while it is being prepared: snapshots, each immutable and
/// complete for its stage, replaced as the preparation goes on. A request works on the snapshot
/// current when it arrived. Thread-safe; empty (null) until the first publish.
class ViewerSceneSlot {
 public:
  ViewerSceneSlot() = default;
  explicit ViewerSceneSlot(std::shared_ptr<const ViewerScene> scene) : scene_(std::move(scene)) {}
  std::shared_ptr<const ViewerScene> scene() const;
  void publish(std::shared_ptr<const ViewerScene> scene);
  /// The preparation failed: requests for data get a 500 with this message from then on.
  void fail(std::string message);
  std::string failure() const;

 private:
  mutable std::mutex mutex_;
  std::shared_ptr<const ViewerScene> scene_;
  std::string failure_;
};

/// load_viewer_scene, publishing each stage to `slot` as it is reached (the coarse one as soon as
/// the cloud is read), the complete scene last. Throws as load_viewer_scene does, after publishing
/// nothing more (the caller decides what the server does then: ViewerSceneSlot::fail).
void load_viewer_scene_in_steps(const ViewerSources& sources, ViewerSceneSlot& slot);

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
///                                                X-Pointvis-Encode-Ms (packing the bits),
///                                                X-Pointvis-Wall-Ms (the whole handler),
///                                                X-Pointvis-Visible (count)
/// Chunks and scalars exist once their stage is reached (404 before, like any index out of range);
/// camera masks and live visibility answer 503 before the complete stage.
/// Never throws for a bad request: 400 / 404 / 405 / 413 with a text body saying what was expected.
ViewerResponse handle_viewer_request(const ViewerScene& scene, ViewerWorkspace& workspace,
                                     const ViewerRequest& request);
/// The same on the slot's current snapshot; before the first one the page is served, /api/scene
/// says {"stage": "reading"} and other routes answer 503; after ViewerSceneSlot::fail, /api/scene
/// says {"stage": "failed", "error": ...} and other data routes answer 500 with the message.
ViewerResponse handle_viewer_request(const ViewerSceneSlot& slot, ViewerWorkspace& workspace,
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
/// The scene (or the slot) must outlive the server.
class ViewerServer {
 public:
  ViewerServer(const ViewerScene& scene, const ViewerServerSettings& settings);
  /// Serves whatever `slot` holds when each request arrives (a scene still being prepared).
  ViewerServer(const ViewerSceneSlot& slot, const ViewerServerSettings& settings);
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
  void start(const ViewerServerSettings& settings);  ///< binds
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
