// Cameras from a COLMAP reconstruction (text model: cameras.txt and images.txt).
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
// Binary models (cameras.bin, images.bin) are refused with a message saying how to convert them:
// `colmap model_converter --input_path DIR --output_path DIR --output_type TXT`.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "pointvis/camera.h"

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
  std::string directory;            ///< the folder the text files were read from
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
/// unreadable file, a binary-only model, an unknown or unsupported camera model, the wrong number
/// of parameters for a model, a non-numeric, NaN or infinite value, sizes outside
/// [1, kMaxImageSide], non-positive focal lengths, a zero quaternion, an unknown or duplicate
/// camera id, a duplicate image id, an empty name, or a points line that is not triples (the
/// sign of a file whose points lines were dropped).
ColmapModel read_colmap_text(const std::string& dir);

/// The parser behind read_colmap_text, on text already in memory; `cameras_source` and
/// `images_source` name the two texts in errors. For tests and fuzzing.
ColmapModel parse_colmap_text(std::string_view cameras_txt, std::string_view images_txt,
                              const std::string& cameras_source, const std::string& images_source);

/// R(q) of the top of this file for q = (qw, qx, qy, qz), normalised first, as a row-major 3x3.
/// Throws Error(bad_argument) for a zero or non-finite quaternion.
std::array<double, 9> rotation_from_quaternion(double qw, double qx, double qy, double qz);

}  // namespace pointvis
