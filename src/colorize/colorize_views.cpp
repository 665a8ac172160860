// Colouring over many views, one photo at a time (colorize.h, colorize_views): the visible masks
// come from the library's batch call, so normals, point spacing and per-view working memory are
// decided once, the way every other front end decides them.
#include "colorize_checks.h"
#include "pointvis/colorize.h"
#include "pointvis/error.h"
#include "pointvis/pipeline.h"

namespace pointvis {

ColorizeResult colorize_views(const PointsView& cloud, std::span<const Camera> cameras, const PhotoSource& photos,
                              const ColorizeSettings& settings, const ColorizeProgress& progress) {
  check_colorize_settings(settings);
  validate_point_cloud(cloud, "cloud");
  VisibleMasksSettings batch;
  batch.visibility = settings.visibility;
  batch.estimate_missing_normals = settings.estimate_missing_normals;
  // One view at a time, in order: the blend adds views in a fixed order (so the same colours come
  // out on every run) and memory holds one photo.
  batch.max_concurrent_views = 1;
  batch.order = PointOrder::input;
  ColorAccumulator acc = make_color_accumulator(cloud.size());
  std::vector<ColorizeViewStats> per_view(cameras.size());
  std::vector<std::string> notes;
  Image storage;
  const VisibleMasksResult masks = compute_visible_masks(cloud, cameras, batch, [&](const VisibleView& v) {
    std::string note;
    const Image* photo = photos(v.index, storage, note);
    ColorizeViewStats& stats = per_view[v.index];
    if (!photo) {
      stats.skipped = true;
      if (!note.empty()) notes.push_back(std::move(note));
    } else {
      stats = add_visible_view_colors(acc, v.points, v.camera, *photo, v.visible, settings, v.index);
      stats.ms += v.stats.ms_total;
    }
    if (progress) progress(v.index, cameras.size(), stats);
  });
  masks.rethrow_if_failed();
  ColorizeResult r = finish_colors(acc, cloud, settings);
  r.per_view = std::move(per_view);
  for (const std::string& w : masks.warnings) notes.push_back(w);
  r.warnings = std::move(notes);
  return r;
}

}  // namespace pointvis
