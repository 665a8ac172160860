// Cameras and points from a COLMAP reconstruction: the text model (cameras.txt, images.txt,
// points3D.txt) and the binary one COLMAP writes by default (cameras.bin, images.bin, points3D.bin).
//
// COLMAP's conventions are ours (camera.h), so nothing is converted:
// - camera frame +x right, +y down, +z forward;
// - images.txt stores world-to-camera: p_cam = R(q) p_world + t with q = (QW, QX, QY, QZ) a
//   Hamilton quaternion, scalar first; R(q) is the usual rotation of the normalised q:
//     [1-2(y²+z²)  2(xy-zw)    2(xz+yw)  ]
//     [2(xy+zw)    1-2(x²+z²)  2(yz-xw)  ]
//     [2(xz-yw)    2(yz+xw)    1-2(x²+y²)]
// - image coordinates have the top-left image corner at (0, 0) and the first pixel's centre at
//   (0.5, 0.5), so COLMAP's cx, cy are used as they are (unlike OpenCV's, see camera.h);
// - the distortion models are OpenCV's, which camera.h implements.
//
// Camera models read (PARAMS in cameras.txt order) and what they become:
//   SIMPLE_PINHOLE  f, cx, cy                        fx = fy = f
//   PINHOLE         fx, fy, cx, cy
//   SIMPLE_RADIAL   f, cx, cy, k                     fx = fy = f, k1 = k
//   RADIAL          f, cx, cy, k1, k2                fx = fy = f
//   OPENCV          fx, fy, cx, cy, k1, k2, p1, p2
// Any other model (the fisheye ones, FULL_OPENCV, FOV, ...) is an error naming it; COLMAP's
// `image_undistorter` turns any model into PINHOLE with undistorted images.
//
// Binary models are little-endian: cameras.bin holds a uint64 count, then per camera uint32
// CAMERA_ID, int32 model id (SIMPLE_PINHOLE 0, PINHOLE 1, SIMPLE_RADIAL 2, RADIAL 3, OPENCV 4),
// uint64 WIDTH, HEIGHT and the model's PARAMS as doubles; images.bin a uint64 count, then per
// image uint32 IMAGE_ID, doubles QW QX QY QZ TX TY TZ, uint32 CAMERA_ID, the NUL-terminated NAME,
// a uint64 count of 2D points and that many (double X, double Y, uint64 POINT3D_ID).
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/point_cloud.h"

namespace pointvis {

/// One registered image of the model.
struct ColmapImage {
  std::string name;      ///< NAME as in images.txt: a path relative to the image folder
  int image_id = 0;      ///< IMAGE_ID
  int camera_id = 0;     ///< CAMERA_ID (the cameras.txt entry it uses)
  std::string model;     ///< that camera's model name, e.g. "PINHOLE"
  Camera camera;         ///< intrinsics, distortion and pose; passes validate_camera
};

struct ColmapModel {
  std::string directory;            ///< the folder the model files were read from
  bool binary = false;              ///< read from cameras.bin / images.bin (else the .txt files)
  std::vector<ColmapImage> images;  ///< in images.txt order
};

/// Reads DIR/cameras.txt and DIR/images.txt. When DIR has no cameras.txt, also looks in the
/// places a COLMAP project keeps its model: DIR/sparse/0, DIR/0 and DIR/sparse (in that order),
/// so the project folder, its `sparse` folder or the model folder itself can be named.
///
/// cameras.txt: one camera per line, "CAMERA_ID MODEL WIDTH HEIGHT PARAMS...".
/// images.txt: two lines per image, "IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME" and then the
/// 2D points line ("X Y POINT3D_ID" triples, possibly empty), which is skipped. As in COLMAP's
/// own reader, blank lines and lines starting with '#' are skipped before an image line, and the
/// line after it is always its points line. NAME is the rest of the line, trimmed.
///
/// Throws Error(bad_input) naming the file and line and what was expected for: a missing or
/// unreadable file, a binary-only model (read_colmap_model reads both), an unknown or unsupported
/// camera model, the wrong number of parameters for a model, a non-numeric, NaN or infinite value,
/// sizes outside [1, kMaxImageSide], non-positive focal lengths, a quaternion that is zero or whose
/// norm is outside [1e-6, 1e6] (COLMAP writes unit quaternions; a moderately scaled one is
/// normalised), an unknown or duplicate camera id, a duplicate image id, an empty name, a points
/// line that is not triples (the sign of a file whose points lines were dropped), or a model with
/// no images.
ColmapModel read_colmap_text(const std::string& dir);

/// The parser behind read_colmap_text, on text already in memory; `cameras_source` and
/// `images_source` name the two texts in errors. For tests and fuzzing.
ColmapModel parse_colmap_text(std::string_view cameras_txt, std::string_view images_txt,
                              const std::string& cameras_source, const std::string& images_source);

/// Reads DIR/cameras.bin and DIR/images.bin (the places searched as read_colmap_text's). The same
/// checks and errors as the text model's, located by file, element ("camera 2", "image 5": the
/// index in the file) and byte offset; a count the file cannot hold, a name without its NUL,
/// bytes after the last record and a truncated record are errors too.
ColmapModel read_colmap_binary(const std::string& dir);
/// The parser behind read_colmap_binary, on bytes already in memory. For tests and fuzzing.
ColmapModel parse_colmap_binary(std::span<const std::byte> cameras_bin, std::span<const std::byte> images_bin,
                                const std::string& cameras_source, const std::string& images_source);

/// Reads the model DIR holds, text or binary: in DIR, then DIR/sparse/0, DIR/0 and DIR/sparse, the
/// first place with cameras.txt (read as text) or cameras.bin (read as binary). The one call for a
/// COLMAP folder (read_cameras in camera_io.h calls it).
ColmapModel read_colmap_model(const std::string& dir);

/// The reconstruction's 3D points (points3D.txt or points3D.bin, found as read_colmap_model finds
/// the model): positions (large coordinates relative to PointCloud::origin, choose_origin),
/// colours, and the extras "point3d_id" (float64), "error" (float64, the mean reprojection error
/// in pixels) and "track_length" (uint32, the number of images that observe the point).
PointCloud read_colmap_points(const std::string& dir);
PointCloud parse_colmap_points_text(std::string_view points_txt, const std::string& source);
PointCloud parse_colmap_points_binary(std::span<const std::byte> points_bin, const std::string& source);

/// R(q) of the top of this file for q = (qw, qx, qy, qz), normalised first, as a row-major 3x3.
/// Throws Error(bad_argument) for a zero or non-finite quaternion.
std::array<double, 9> rotation_from_quaternion(double qw, double qx, double qy, double qz);

}  // namespace pointvis
