// Cameras from the files other tools write: one reader per format and read_cameras, which tells
// the formats apart, so every front end (CLI, Python) reads cameras with one call.
//
// Every reader returns cameras in the library's conventions (camera.h: OpenCV camera axes,
// world_to_camera, image coordinates with the top-left corner at (0, 0) and the first pixel's centre
// at (0.5, 0.5)), each passing validate_camera. Every reader is safe on untrusted input and throws
// Error(bad_input) naming the file, the line (text), the element ("camera 3", "frame 12", "image
// 5") or the byte offset (binary), and what was expected.
//
// Rotations: a pose read from a file whose rotation block is off orthonormal by at most
// kRotationRepairTolerance (camera.h) is replaced by the nearest rotation; when it was off by
// more than kRotationNoteThreshold the reader says so in CameraSet::notes. Further off is an error.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/point_cloud.h"

namespace pointvis {

/// Below this deviation from orthonormal (largest |R R^T - I| entry) a rotation read from a file is
/// taken as rounding of its printed digits and repaired without a note.
inline constexpr double kRotationNoteThreshold = 1e-6;

struct NamedCamera {
  /// The file's own name for the camera: the image name (COLMAP), the frame's file_path (NeRF),
  /// the "name" key (camera JSON); empty when the file gives none.
  std::string name;
  Camera camera;
};

enum class CameraFileFormat { camera_json, colmap_text, colmap_binary, nerf_transforms, open3d_pinhole };

/// What a camera reader found.
struct CameraSet {
  std::vector<NamedCamera> cameras;  ///< in file order; never empty (an empty file is an error)
  /// Things the reader did that the caller may want to print, one sentence each, naming the file:
  /// frames skipped because their image is missing, rotations re-orthonormalised.
  std::vector<std::string> notes;
  CameraFileFormat format = CameraFileFormat::camera_json;
};

/// Reads the cameras of `path`, whatever tool wrote it:
/// - a folder: a COLMAP model, text (cameras.txt, images.txt) or binary (cameras.bin, images.bin),
///   in the folder or its sparse/0, 0 or sparse subfolder (colmap.h, read_colmap_model);
/// - COLMAP's cameras.txt / images.txt / cameras.bin / images.bin / points3D.*: the model in that
///   file's folder;
/// - a .json file holding a NeRF / instant-ngp / nerfstudio transforms file (it has "frames"),
///   an Open3D PinholeCameraParameters or PinholeCameraTrajectory (it has "class_name"), or the
///   library's camera JSON (camera.h: one camera, a list, or {"cameras": [...]}).
/// Anything else is Error(bad_input) naming the path and listing what is read.
CameraSet read_cameras(const std::string& path);

/// The library's camera JSON (camera.h), with names and notes.
CameraSet read_camera_json_set(const std::string& path);

/// NeRF "transforms.json" as written by the NeRF synthetic data, instant-ngp (colmap2nerf.py) and
/// nerfstudio. Per frame: "file_path" (relative to the file's folder; a path without an extension
/// is also tried with .png, .jpg, .jpeg) and "transform_matrix", the 4x4 camera-to-world matrix in
/// OpenGL axes (AxisConvention::opengl). Intrinsics at the top level, and per frame overriding it:
///   "w", "h" (pixels; when absent, the size of the frame's image file);
///   "fl_x", "fl_y" (pixels), or "camera_angle_x" / "camera_angle_y" (the full field of view in
///   radians: fl = size / 2 / tan(angle / 2)); a missing fl_y is fl_x;
///   "cx", "cy" (pixels, top-left corner convention as ours; default w / 2, h / 2);
///   "k1", "k2", "k3", "p1", "p2" (OpenCV's radial-tangential model, default 0);
///   "camera_model" if given must be "OPENCV" or "PINHOLE" (fisheye models are refused).
/// Frames whose image file does not exist are skipped, each with a note, when
/// `skip_frames_without_image` is set (the default: a pose without its picture is of no use to
/// colourising and a sign of a mismatched folder); with it unset they are kept, and then every
/// frame needs "w" and "h". A file whose every frame is skipped is an error.
CameraSet read_nerf_transforms(const std::string& path, bool skip_frames_without_image = true);

/// Open3D's PinholeCameraParameters JSON (o3d.io.write_pinhole_camera_parameters), or a
/// PinholeCameraTrajectory (a "parameters" list of them). "extrinsic" is world-to-camera with
/// OpenCV axes and "intrinsic_matrix" the 3x3 K, both stored column by column (Eigen's order).
/// Open3D puts pixel centres at integer coordinates (its PrimeSense default has cx = 319.5 for
/// 640 pixels), so 0.5 is added to cx and cy. Cameras are named "0", "1", ... in file order.
CameraSet read_open3d_camera(const std::string& path);

// ---- Where a scan was taken from -----------------------------------------------------------------

/// The positions a scan was measured from (scanner stations, depth-camera poses), in world
/// coordinates, each with the id the cloud's points name it by.
struct SensorPositions {
  std::vector<Vec3d> positions;
  std::vector<std::int64_t> ids;  ///< one per position, all different
};

/// A JSON list of sensor positions: either [[x, y, z], ...], whose ids are 0, 1, ... in file
/// order, or [{"id": N, "position": [x, y, z]}, ...] for ids that are not list indices (a LAS
/// file's point_source_id, say). At least one entry; finite coordinates; whole, distinct ids.
/// Throws Error(bad_input) naming the file and the entry.
SensorPositions read_sensor_positions(const std::string& path);

/// Per point of `cloud`, the index into `sensors.positions` of the sensor whose id the point's
/// `property` (a PointCloud::extra attribute) holds. Throws Error(bad_input) naming `cloud_source`,
/// the point and its value when a value is not a whole number or names no sensor, and naming the
/// cloud's properties when it has no `property`.
std::vector<std::uint32_t> sensor_of_each_point(const PointCloud& cloud, const std::string& property,
                                                const SensorPositions& sensors, const std::string& cloud_source,
                                                const std::string& sensors_source);

}  // namespace pointvis
