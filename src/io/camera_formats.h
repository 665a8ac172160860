// Internal (src/io): the camera-file readers of camera_io.h on JSON already parsed, so that
// read_cameras parses a .json file once and hands it to the reader its contents call for.
#pragma once

#include <string>

#include "json_fields.h"
#include "pointvis/camera_io.h"

namespace pointvis::camera_formats {

CameraSet camera_json(const json_fields::json& value, const std::string& path);
CameraSet nerf_transforms(const json_fields::json& value, const std::string& path, bool skip_frames_without_image);
CameraSet open3d_camera(const json_fields::json& value, const std::string& path);

/// Poses from files go through this: the nearest rotation (orthonormalize_rotation), with a note
/// in `set` when the block was off by more than kRotationNoteThreshold, and an error at `where`
/// (naming `key`) when it is not a rotation.
void repair_rotation(std::array<double, 16>& transform, const std::string& key, const json_fields::Where& where,
                     CameraSet& set);

}  // namespace pointvis::camera_formats
