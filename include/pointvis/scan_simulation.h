// Scans as users hold them, for the accuracy benchmark (issue 11): a terrestrial LiDAR scan and a
// fused RGB-D / photogrammetry scan simulated by ray casting a mesh, and real RGB-D frames fused
// and scored against their own measured depth. Each gives positions only (no normals), the place
// each point truly came from where that is known, and the views to score.
//
// Units are the mesh's (or, for real frames, metres). Depth is camera z (camera.h); a depth image
// holds 0 where the sensor measured nothing. Cameras follow camera.h (OpenCV axes, pixel (i, j)
// covers [i, i+1) x [j, j+1)).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/eval.h"
#include "pointvis/point_cloud.h"

namespace pointvis {

/// Points as a sensor reports them, with what is known of where they came from.
struct ScanPoints {
  PointCloud cloud;                   ///< positions as measured (noise, drift); no normals
  /// Per point: where its ray truly met the surface (the position ground truth is cast at).
  /// Empty for real data.
  std::vector<Vec3f> surface;
  std::vector<std::uint32_t> sensor;  ///< per point: the station or frame that measured it
  std::vector<Vec3d> sensor_positions;///< per station or frame: where the sensor stood (world)
};

// ---- Terrestrial LiDAR --------------------------------------------------------------------------

/// A spinning scanner at each station: scan lines at fixed elevations (the sparse direction),
/// points along each line at a fixed azimuth step (the dense one), as terrestrial and mobile
/// LiDAR sample: density anisotropic, falling with range squared.
struct LidarScanSettings {
  std::vector<Vec3d> stations;       ///< scanner positions, world units; at least one
  double azimuth_step_deg = 0.25;    ///< along a line; (0, 10]
  double elevation_step_deg = 1.0;   ///< between lines; (0, 10]
  double min_elevation_deg = -80;    ///< lines from min to max elevation, inclusive; in [-90, 90]
  double max_elevation_deg = 40;
  /// Range noise: Gaussian, sigma = range_noise + range_noise_per_unit * range (world units),
  /// along the ray. Both finite, >= 0.
  double range_noise = 0;
  double range_noise_per_unit = 0;
  Vec3d up{0, 1, 0};                 ///< the scanner's spin axis (need not be unit; not zero)
  std::uint64_t seed = 1;
  int threads = 0;                   ///< ray-casting threads; 0 = all cores
};

/// Casts every ray of every station; a ray that meets nothing gives no point. Points are in
/// station order, then line by line. Throws Error(bad_argument) for settings outside their
/// ranges, no station, or a non-finite station.
ScanPoints simulate_lidar_scan(const RayCaster& scene, const LidarScanSettings& settings);

// ---- Depth images -------------------------------------------------------------------------------

struct DepthImage {
  int width = 0, height = 0;
  std::vector<float> depth;  ///< row-major, camera z; 0 where nothing was measured
};

/// The depth a perfect sensor at `camera` measures: per pixel, camera z of the first hit of the
/// ray through the pixel centre (x + 0.5, y + 0.5); 0 where the ray meets nothing. Perspective,
/// undistorted cameras only (Error(bad_argument) otherwise).
DepthImage render_depth(const RayCaster& scene, const Camera& camera, int threads = 0);

/// Every `stride`-th pixel in x and y (from pixel 0) with a depth > 0, unprojected through its
/// centre with `cameras[k]` (the pose the fusion believes), as one cloud; sensor = frame index,
/// sensor_positions = each camera's eye. `surface` stays empty. Throws Error(bad_argument) for
/// unequal counts, an image of another size than its camera, a non-finite depth, or stride < 1.
ScanPoints fuse_depth_images(std::span<const DepthImage> images, std::span<const Camera> cameras, int stride = 1);

/// Ground-truth labels of points against one view's measured depth.
inline constexpr std::uint8_t kLabelHidden = 0;
inline constexpr std::uint8_t kLabelVisible = 1;
inline constexpr std::uint8_t kLabelUnscored = 2;

/// Depth noise of a structured-light or time-of-flight sensor: sigma(z) = quadratic * z^2 +
/// constant (world units); Khoshelham and Elberink (2012) measured quadratic ~ 1.4e-3 to 1.6e-3
/// per metre for the Kinect / PrimeSense sensor.
struct DepthNoiseModel {
  double quadratic = 1.5e-3;
  double constant = 0;
  double sigma(double z) const { return quadratic * z * z + constant; }
};

/// Per point, against the view's own measurement D at the pixel it lands in (pixel_of, camera.h):
///   kLabelUnscored  outside the image, or D = 0 (no depth there), or z < D - band (in front of
///                   what the sensor saw: free-space noise or an outlier, neither seen nor hidden);
///   kLabelVisible   |z - D| <= band;
///   kLabelHidden    z > D + band (behind the measured surface);
/// with band = band_sigmas * sqrt(2) * noise.sigma(D): the difference of two measurements, the
/// point's and the view's, each with sigma(D). Throws Error(bad_argument) for an image of another
/// size than the camera, or band_sigmas not finite and > 0.
std::vector<std::uint8_t> depth_image_labels(const Camera& camera, const DepthImage& image,
                                             std::span<const Vec3f> positions, const DepthNoiseModel& noise,
                                             double band_sigmas = 3);

/// A 16-bit greyscale PNG of depth steps (0 = none), scaled by `units_per_step` (0.001 for
/// millimetres to metres). Throws Error(bad_input) naming the file for anything else.
DepthImage read_depth_png(const std::string& path, double units_per_step);

/// Open3D / Redwood trajectory.log: per frame a line of three integers, then four lines of four
/// numbers, the camera-to-world matrix (OpenCV axes). Returns the cameras: intrinsics from
/// `intrinsics` (its world_to_camera ignored), world_to_camera = the inverse of each pose, the
/// rotation re-orthonormalised (the file's rounding leaves it off by up to ~1e-4). Throws
/// Error(bad_input) naming the file and line for a malformed file or a block that is not a rigid
/// motion (rotation off by more than 1e-2).
std::vector<Camera> read_trajectory_log(const std::string& path, const Camera& intrinsics);

// ---- Fused RGB-D / photogrammetry scan ----------------------------------------------------------

/// Depth frames rendered from `frames` (render_depth), with depth-dependent noise, unprojected
/// with a pose that drifts slowly from frame to frame (a random walk of small rotations about the
/// eye and translations), as registration leaves it: one surface seen from several frames appears
/// in several layers. `surface` holds each point's true hit.
struct FusedScanSettings {
  DepthNoiseModel noise{0.0015, 0};   ///< sigma(z) along the ray, world units
  double drift_rotation_deg = 0.2;   ///< per frame: sigma of each axis of the rotation step; >= 0
  double drift_translation = 0.003;  ///< per frame: sigma of each axis of the translation step (world); >= 0
  int stride = 2;                    ///< every stride-th pixel in x and y; >= 1
  std::uint64_t seed = 1;
  int threads = 0;  ///< ray-casting threads; 0 = all cores
};

/// Frames are fused in order; the drift of frame k is the sum of k random steps (frame 0 exact).
/// Throws Error(bad_argument) for settings out of range and as render_depth.
ScanPoints simulate_fused_scan(const RayCaster& scene, std::span<const Camera> frames, const FusedScanSettings& settings);

/// The camera a drifted pose estimate gives: `camera` moved by the drift of `frame` in
/// simulate_fused_scan (same seed and settings). Exposed for tests.
Camera drifted_camera(const Camera& camera, std::size_t frame, const FusedScanSettings& settings);

// ---- A benchmark case from a JSON file ------------------------------------------------------------

/// What `pointvis eval --scan SPEC.json` evaluates: a scan, the views to score and their truth.
struct ScanCase {
  std::string description;
  ScanPoints points;
  std::vector<Camera> views;
  /// Mesh truth: ray-cast at points.surface (or at the points themselves where surface is
  /// empty). Absent for real frames.
  std::optional<RayCaster> scene;
  std::string mesh_path;
  /// Depth-image truth (real frames): per view, per point, a kLabel* value. Empty with a mesh.
  std::vector<std::vector<std::uint8_t>> labels;
};

/// Reads a case file. Paths inside it are relative to the file's folder. Kinds:
///   {"kind": "lidar", "mesh": M, "views": CAMERAS.json, "stations": [[x,y,z], ...],
///    "azimuth_step_deg", "elevation_step_deg", "min_elevation_deg", "max_elevation_deg",
///    "range_noise", "range_noise_per_unit", "up", "seed"}            (LidarScanSettings)
///   {"kind": "fused", "mesh": M, "trajectory": CAMERAS.json, "fuse": [frame indices],
///    "held_out": [frame indices], "noise_quadratic", "noise_constant", "drift_rotation_deg",
///    "drift_translation", "stride", "seed"}                           (FusedScanSettings)
///   {"kind": "rgbd_frames", "depth": [PNG, ...], "depth_units_per_step", "trajectory": LOG,
///    "intrinsics": CAMERA.json, "fuse": [...], "held_out": [...], "stride",
///    "noise_quadratic", "noise_constant", "band_sigmas"}              (real frames, depth truth)
/// Keys left out take the settings' defaults. Throws Error(bad_input) naming the file and key for
/// anything malformed, and what the readers and simulations throw.
ScanCase load_scan_case(const std::string& path);

}  // namespace pointvis
