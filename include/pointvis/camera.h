// Pinhole cameras.
//
// Conventions (one set, used by every function in the library):
// - Camera frame: OpenCV's. +x right, +y down, +z forward (the camera looks along +z).
// - `world_to_camera` is the 4x4 row-major matrix [R t; 0 0 0 1] taking world points to the
//   camera frame: p_cam = R * p_world + t. The eye (camera centre) is -R^T t.
// - Image coordinates: u to the right, v down, in pixels, with the image's top-left corner at
//   (0, 0). Pixel (i, j) covers u in [i, i+1), v in [j, j+1); its centre is (i + 0.5, j + 0.5).
//   (COLMAP and pbrt use this convention. OpenCV puts pixel centres at integers: add 0.5 to an
//   OpenCV calibration's cx, cy.)
// - Projection: u = fx * x / z + cx, v = fy * y / z + cy. A point lands in pixel
//   (floor(u), floor(v)) when 0 <= u < width, 0 <= v < height and z > 0.
// - Depth is the camera-frame z: distance along the optical axis, not along the ray. It is linear
//   over the screen for a plane, which the window filter and gap filling rely on. (The paper says
//   "distance to the view point"; the two orderings differ only between points at different
//   angles within one pixel, by far less than a point spacing.)
// - Look-at cameras: the image's up is `up` projected onto the image plane; `fov_y_deg` is the
//   full vertical field of view; square pixels; principal point at the image centre.
// - Orthographic cameras (Projection::orthographic): u = fx * x + cx, v = fy * y + cy with fx, fy
//   in pixels per world unit; depth is still camera z, and only points with z > 0 (in front of
//   the camera's plane) are seen. Every viewing ray is parallel to +z.
// - Lens distortion (perspective only), the OpenCV / COLMAP "OPENCV" model (k3 as in OpenCV's
//   five-coefficient form): with x = X/Z, y = Y/Z and r2 = x^2 + y^2,
//   x' = x (1 + k1 r2 + k2 r2^2 + k3 r2^3) + 2 p1 x y + p2 (r2 + 2 x^2),
//   y' = y (1 + k1 r2 + k2 r2^2 + k3 r2^3) + p1 (r2 + 2 y^2) + 2 p2 x y,  u = fx x' + cx, v = fy y' + cy.
//   COLMAP's SIMPLE_RADIAL and RADIAL are this with fewer coefficients.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "pointvis/vec.h"

namespace pointvis {

enum class Projection { perspective, orthographic };

/// Lens distortion coefficients (all zero: none). See the top of this file.
struct Distortion {
  double k1 = 0, k2 = 0, k3 = 0, p1 = 0, p2 = 0;
  bool any() const { return k1 != 0 || k2 != 0 || k3 != 0 || p1 != 0 || p2 != 0; }
};

struct Camera {
  int width = 0;   ///< pixels
  int height = 0;  ///< pixels
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::array<double, 16> world_to_camera{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  Projection projection = Projection::perspective;
  Distortion distortion;
};

/// Largest width or height accepted, and largest pixel count (2^28, about 16k x 16k).
inline constexpr int kMaxImageSide = 32768;
inline constexpr long long kMaxImagePixels = 1LL << 28;

/// Largest magnitude of a camera position coordinate (eye, target): the hot loops work in float,
/// whose range ends at 3.4e38; a camera further out than 1e30 cannot see a float cloud anyway.
inline constexpr double kMaxCoordinate = 1e30;

struct LookAt {
  Vec3d eye;
  Vec3d target;
  Vec3d up{0, 1, 0};
  double fov_y_deg = 40;
  int width = 1024;
  int height = 1024;
  /// > 0: an orthographic camera showing this many world units vertically (fov_y_deg unused).
  double ortho_height = 0;
};

/// Throws Error(bad_argument) naming the problem: eye == target, up parallel to the view
/// direction, fov outside (0, 180), non-finite values, coordinates of eye or target beyond
/// kMaxCoordinate, sizes outside [1, kMaxImageSide].
Camera make_look_at_camera(const LookAt& look_at);

/// Throws Error(bad_argument) for non-positive or non-finite fx, fy, non-finite cx, cy, a
/// rotation block that is not orthonormal with determinant +1 (tolerance 1e-4; see
/// orthonormalize_rotation for poses from files), a last row other than 0 0 0 1, or bad sizes.
Camera make_pinhole_camera(int width, int height, double fx, double fy, double cx, double cy,
                           const std::array<double, 16>& world_to_camera);

/// Checks a Camera built by hand; the same rules as make_pinhole_camera.
void validate_camera(const Camera& camera);

// ---- poses from other tools ------------------------------------------------------------------------

/// Which way a camera frame's axes point. opencv (the library's, and COLMAP's, OpenCV's, Open3D's):
/// +x right, +y down, the camera looks along +z. opengl (also Blender, NeRF, instant-ngp,
/// nerfstudio): +x right, +y up, the camera looks along -z. The two differ by a half turn about x:
/// (x, y, z)_opencv = (x, -y, -z)_opengl.
enum class AxisConvention { opencv, opengl };

/// How far a rotation block read from a file may be from orthonormal and still be taken as a
/// rotation: the largest |(R R^T - I)_ij|. Real trajectories written with a few digits, or
/// accumulated in float, are off by 1e-4 or so; a matrix further off than this is a scale, a
/// shear or garbage, not a rotation.
inline constexpr double kRotationRepairTolerance = 1e-2;

/// Replaces the 3x3 rotation block of the row-major 4x4 (or 3x4) `transform` by the nearest
/// rotation (the orthogonal factor of its polar decomposition), leaving the translation column as
/// it is, and returns how far the block was from orthonormal (the largest |(R R^T - I)_ij|; 0 for an
/// exact rotation). Throws Error(bad_argument) for a non-finite block, one further than
/// kRotationRepairTolerance from orthonormal, or a reflection (determinant < 0).
double orthonormalize_rotation(std::array<double, 16>& transform);

/// world_to_camera (this library's convention) of a camera whose pose is given as
/// camera-to-world, the camera's frame in world coordinates (row-major 4x4 [R t; 0 0 0 1]: the
/// columns of R are the camera's axes, t its centre), with the camera axes of `convention`. The
/// rotation block must be a rotation (orthonormalize_rotation first for poses read from files).
std::array<double, 16> world_to_camera_from_camera_to_world(const std::array<double, 16>& camera_to_world,
                                                           AxisConvention convention);

/// The same camera with a world_to_camera whose camera frame follows the library's convention,
/// given one (p_cam = R p + t) whose camera frame follows `convention`.
std::array<double, 16> world_to_camera_in_opencv_axes(const std::array<double, 16>& world_to_camera,
                                                      AxisConvention convention);

/// The camera `camera` (posed in world coordinates) expressed in the frame of a cloud whose
/// positions are relative to `origin` (world = origin + position, PointCloud::origin): the same
/// image of the same world points, with world_to_camera's translation taking local positions.
/// Computed in double, so a camera at UTM coordinates (500005, 4000005, 130) over a cloud with
/// origin (500000, 4000000, 0) keeps millimetre precision. Intrinsics and distortion are unchanged.
Camera camera_relative_to(const Camera& camera, Vec3d origin);

/// Camera centre in world coordinates (for an orthographic camera: the origin of its plane).
Vec3d eye_position(const Camera& camera);
/// Unit direction from a world point towards the camera along its viewing ray: towards the eye
/// for a perspective camera, -view_direction for an orthographic one. The paper's V.
Vec3d direction_to_camera(const Camera& camera, Vec3d world);

/// direction_to_camera for hot loops, in float and not normalised: eye - p for a perspective
/// camera, the constant -view_direction for an orthographic one.
struct TowardsCamera {
  Vec3f eye;
  Vec3f constant;
  bool orthographic = false;
  Vec3f operator()(Vec3f p) const { return orthographic ? constant : eye - p; }
};
TowardsCamera towards_camera(const Camera& camera);
/// Unit viewing direction (+z of the camera) in world coordinates.
Vec3d view_direction(const Camera& camera);

/// World point -> camera frame.
Vec3d to_camera(const Camera& camera, Vec3d world);
/// Camera frame -> world.
Vec3d to_world(const Camera& camera, Vec3d cam);

/// Image coordinates and depth of a world point; `depth <= 0` means behind the camera.
struct ImagePoint {
  double u = 0, v = 0, depth = 0;
};
ImagePoint project(const Camera& camera, Vec3d world);

/// Pixel index (y * width + x) a world point lands in, or -1 when it is behind the camera or
/// outside the image. This is the one definition of "which pixel" every pass of the library uses:
/// the point rounded to float and projected in float arithmetic (u = fx x / z + cx, ... as at the
/// top of this file, then floor), so a user's pixel_of agrees with the masks entry by entry.
long long pixel_of(const Camera& camera, Vec3d world);

/// The world point seen at image coordinates (u, v) at the given depth (camera z).
Vec3d unproject(const Camera& camera, double u, double v, double depth);

/// A look-at view framing the bounding box [lo, hi]: it looks at the box centre from the
/// direction `from` (need not be unit), far enough that the bounding sphere fits the field of view.
Camera frame_bounds(Vec3f lo, Vec3f hi, int width, int height, double fov_y_deg = 40,
                    Vec3d from = {0, 0, 1}, Vec3d up = {0, 1, 0});

/// Camera JSON, the format every command accepts. Either the look-at form
///   {"width":W,"height":H,"eye":[x,y,z],"target":[x,y,z],"up":[0,1,0],"fov_y_deg":40}
/// or the intrinsics form
///   {"width":W,"height":H,"fx":..,"fy":..,"cx":..,"cy":..,"world_to_camera":[16 numbers, row-major]}.
/// "up" defaults to [0,1,0] and "fov_y_deg" to 40. In the intrinsics form:
/// - "K": [[fx,0,cx],[0,fy,cy],[0,0,1]] (or its 9 numbers row by row) may stand for fx, fy, cx, cy;
/// - the pose is "world_to_camera" (p_cam = R p_world + t) or "camera_to_world" (its inverse: the
///   columns of R are the camera's axes in the world, t is the camera centre), each a 4x4 matrix or
///   the 3x4 [R|t] above its last row, flat row by row or as a list of rows;
/// - "convention": "opencv" (camera axes x right, y down, looking along +z: the library's) or
///   "opengl" (x right, y up, looking along -z: NeRF's, Blender's) says which camera axes the pose
///   uses; it is required with "camera_to_world" and defaults to "opencv" with "world_to_camera";
/// - a rotation block off orthonormal by at most kRotationRepairTolerance is replaced by the
///   nearest rotation (read_camera_json_set reports it in its notes), further off is an error;
/// - "distortion": {"k1":..,"k2":..,"k3":..,"p1":..,"p2":..} (missing coefficients are 0).
/// Optional in both forms: "projection": "perspective" (default) or "orthographic" (look-at form:
/// with "ortho_height" > 0, the world units seen vertically, instead of "fov_y_deg"); "name" (a
/// string naming the camera) and "comment" (anything, ignored).
/// Any other key is an error naming it and the nearest valid key ("fov": did you mean
/// "fov_y_deg"?). Missing keys, keys of both forms at once, wrong types or bad values throw
/// Error(bad_input) naming `source`, the key and, in a list, the camera's index. Nesting deeper
/// than 64 levels is an error, found while parsing.
Camera camera_from_json(const std::string& json_text, const std::string& source = "<camera json>");
/// Reads a file holding one camera object, or a JSON list of them (then throws unless it has one).
Camera read_camera_json(const std::string& path);
/// Reads a file holding a camera object, a list of camera objects or {"cameras": [...]}
/// (read_camera_json_set in camera_io.h also returns their names and the notes).
std::vector<Camera> read_cameras_json(const std::string& path);
/// The intrinsics form, which round-trips any Camera.
std::string camera_to_json(const Camera& camera);

}  // namespace pointvis
