// Which normals the visibility stages get (pipeline.h): the policy every front end shares.
#include "pointvis/normals.h"
#include "pointvis/pipeline.h"

namespace pointvis {

VisibilityNormals normals_for_visibility(std::span<const Vec3f> positions, std::span<const Vec3f> given,
                                         bool estimate, std::span<const Camera> cameras) {
  VisibilityNormals r;
  if (!given.empty() || !estimate || positions.empty()) {
    r.normals = given;
    return r;
  }
  NormalEstimate e = estimate_normals(positions);
  // Consistent and outward is right for objects; an open scan (a wall, a room) may come out facing
  // away from the cameras that look at it, and back-point removal would then hide all of it.
  r.turned = orient_pieces_toward_views(positions, e.normals, e.piece, cameras);
  r.degenerate = e.degenerate;
  r.estimated = std::move(e.normals);
  r.normals = r.estimated;
  return r;
}

}  // namespace pointvis
