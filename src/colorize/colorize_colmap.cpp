// Colouring from a COLMAP folder (colorize.h, colorize_colmap): the model's cameras, its photos
// read one at a time from the photo folder, and never a file outside that folder unless allowed.
#include <filesystem>

#include "pointvis/colorize.h"
#include "pointvis/error.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;

// Whether `name`, relative to the photo folder, stays inside it (judged on the text: an absolute
// path, or more "../" than folders above it, leaves).
bool stays_inside(const std::string& name) {
  const fs::path p(name);
  if (p.is_absolute() || p.has_root_name() || p.has_root_directory()) return false;
  int depth = 0;
  for (const fs::path& part : p.lexically_normal()) {
    if (part == "..") --depth;
    else if (part != "." && !part.empty()) ++depth;
    if (depth < 0) return false;
  }
  return true;
}

}  // namespace

ColmapColorizeResult colorize_colmap(const PointsView& cloud, const std::string& colmap_dir, const std::string& images_dir,
                                     const ColorizeSettings& settings, const ColmapPhotoSettings& photos,
                                     const ColorizeProgress& progress) {
  std::error_code ec;
  if (!fs::is_directory(images_dir, ec))
    throw_bad_input(in_file(images_dir), "not a folder; expected the folder holding the photos named in images.txt");
  ColmapModel model = read_colmap_text(colmap_dir);
  const std::string images_txt = (fs::path(model.directory) / "images.txt").string();
  if (model.images.empty()) throw_bad_input(in_file(images_txt), "lists no images; expected at least one registered image");
  std::vector<Camera> cameras;
  std::vector<std::string> paths;
  for (std::size_t k = 0; k < model.images.size(); ++k) {
    const ColmapImage& image = model.images[k];
    if (!photos.allow_outside_folder && !stays_inside(image.name)) {
      const ErrorLocation where = at_element(images_txt, "image", image.image_id);
      throw_bad_input(where, "the name '" + image.name + "' leads outside the photo folder " + images_dir +
                                 "; expected a path inside it (allow_outside_folder, `pointvis colorize "
                                 "--allow-outside-images`, reads it anyway)");
    }
    cameras.push_back(image.camera);
    paths.push_back((fs::path(images_dir) / image.name).string());
  }

  ColmapColorizeResult r;
  const auto source = [&](std::size_t k, Image& storage, std::string& skip_note) -> const Image* {
    const ColmapImage& entry = model.images[k];
    std::error_code missing;
    if (photos.skip_missing && !fs::is_regular_file(paths[k], missing)) {
      skip_note = "skipped image " + std::to_string(entry.image_id) + ": " + paths[k] + " does not exist";
      return nullptr;
    }
    storage = read_image(paths[k]);
    if (storage.width != entry.camera.width || storage.height != entry.camera.height)
      throw_bad_input(in_file(paths[k]), "is " + std::to_string(storage.width) + "x" + std::to_string(storage.height) +
                                             " pixels; expected " + std::to_string(entry.camera.width) + "x" +
                                             std::to_string(entry.camera.height) + " as camera " +
                                             std::to_string(entry.camera_id) +
                                             " of the COLMAP model says (photos resized after the reconstruction?)");
    ++r.photos_used;
    return &storage;
  };
  const auto named_progress = [&](std::size_t k, std::size_t views, const ColorizeViewStats& s) {
    if (!progress) return;
    ColorizeViewStats named = s;
    named.photo = paths[k];
    progress(k, views, named);
  };
  r.colors = colorize_views(cloud, cameras, source, settings, named_progress);
  for (std::size_t k = 0; k < paths.size(); ++k) r.colors.per_view[k].photo = paths[k];
  r.images = std::move(model.images);
  return r;
}

}  // namespace pointvis
