// Internal (src/io): what the COLMAP text and binary readers share (include/pointvis/colmap.h):
// the camera models with their COLMAP ids and parameters, the checks of a camera and of a pose,
// and where a model's files are found. Each check returns what is wrong (empty when nothing is),
// so that each reader reports it at its own location: file:line for text, file and byte offset
// and element for binary.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "pointvis/camera.h"

namespace pointvis::colmap {

struct ModelLayout {
  const char* name;
  int id;              ///< COLMAP's CameraModelId, as cameras.bin stores it
  const char* params;  ///< for messages, in PARAMS order
  std::size_t count;
};

/// The models read (colmap.h), or null; `known` is set when the name or id is one of COLMAP's
/// other models (fisheye, FULL_OPENCV, ...), so an error can say "not supported" rather than
/// "unknown".
const ModelLayout* find_model(std::string_view name, bool& known);
const ModelLayout* find_model(int id, bool& known);
std::string supported_models();

/// A camera of `layout` with these sizes and parameters (pose: identity); an empty `problem` when
/// it is valid, else what is wrong with it.
Camera intrinsics(const ModelLayout& layout, long long width, long long height, std::span<const double> params,
                  std::string& problem);

/// world_to_camera for COLMAP's (qw, qx, qy, qz) and (tx, ty, tz); an empty `problem` when the
/// quaternion is finite with a norm in [kMinQuaternionNorm, kMaxQuaternionNorm].
std::array<double, 16> pose(const std::array<double, 4>& q, const std::array<double, 3>& t, std::string& problem);

/// COLMAP writes unit quaternions; hand-written models may scale them, which the normalisation
/// undoes. A norm far from 1 is corrupt data, not a scaled rotation.
inline constexpr double kMinQuaternionNorm = 1e-6, kMaxQuaternionNorm = 1e6;

/// The folder of `dir` holding a COLMAP model whose cameras file is `cameras_file`
/// ("cameras.txt" or "cameras.bin"): dir itself, dir/sparse/0, dir/0 or dir/sparse, in that
/// order; empty when none has it.
std::filesystem::path model_folder(const std::filesystem::path& dir, const char* cameras_file);

}  // namespace pointvis::colmap
