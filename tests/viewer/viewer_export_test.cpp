// load_viewer_scene on the files `pointvis view` takes, and export_viewer's static folder.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "pointvis/eval.h"
#include "pointvis/io.h"
#include "pointvis/viewer.h"
#include "test_support.h"
#include "viewer_scenes.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;

std::string decode_base64(const std::string& text) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    return c == '+' ? 62 : c == '/' ? 63 : -1;
  };
  std::string out;
  unsigned buffer = 0;
  int bits = 0;
  for (char c : text) {
    const int v = value(c);
    if (v < 0) break;
    buffer = buffer << 6 | static_cast<unsigned>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((buffer >> bits) & 0xFF);
    }
  }
  return out;
}

/// The string literal of an exported data/*.js file.
std::string exported_value(const std::string& path) {
  const std::string text = test::read_text(path);
  const auto eq = text.find("] = ");
  EXPECT_NE(eq, std::string::npos) << path;
  return nlohmann::json::parse(text.substr(eq + 4, text.rfind(';') - eq - 4)).get<std::string>();
}

ViewerScene small_scene(const test::TempDir& dir, std::vector<ViewerCamera> cameras = {}) {
  const test::SphereWall s = test::sphere_in_front_of_wall();
  ViewerSources sources;
  sources.cloud_path = dir.file("scene.ply");
  sources.first_level_points = 4096;
  return make_viewer_scene(s.cloud, std::move(cameras), {}, {}, sources);
}

TEST(ViewerExport, WritesThePageInlineAndEveryRouteAsTheServerAnswersIt) {
  test::TempDir dir;
  const test::SphereWall s = test::sphere_in_front_of_wall();
  const ViewerScene scene = small_scene(dir, {{"c", s.camera, {}}});
  const std::string out = dir.file("export");
  export_viewer(scene, out);
  const std::string html = test::read_text(out + "/index.html");
  EXPECT_NE(html.find("window.POINTVIS_STATIC = true"), std::string::npos);
  EXPECT_EQ(html.find("src=\"viewer.js\""), std::string::npos) << "a file:// page cannot load a module file";
  EXPECT_NE(html.find("class Renderer"), std::string::npos) << "viewer.js inlined";

  const nlohmann::json j = nlohmann::json::parse(exported_value(out + "/data/scene.js"));
  EXPECT_EQ(j["points"], s.cloud.size());
  EXPECT_FALSE(j["live_visibility"]);
  ViewerWorkspace ws;
  for (std::size_t k = 0; k < j["chunks"].size(); ++k)
    for (const char* attribute : {"positions", "colors", "normals"}) {
      const std::string route = "points/" + std::to_string(k) + "/" + attribute;
      const std::string file = out + "/data/points_" + std::to_string(k) + "_" + attribute + ".js";
      EXPECT_EQ(decode_base64(exported_value(file)), handle_viewer_request(scene, ws, {"GET", "/api/" + route, {}}).body)
          << route;
    }
  // The camera's mask, computed at export time: the live answer for that camera.
  EXPECT_EQ(decode_base64(exported_value(out + "/data/cameras_0_mask.js")),
            handle_viewer_request(scene, ws, {"POST", "/api/visibility", camera_to_json(s.camera)}).body);
}

TEST(ViewerExport, RefusesAForeignFolderAndCleansUpAnEarlierExport) {
  test::TempDir dir;
  const ViewerScene scene = small_scene(dir);
  fs::create_directories(dir.path() / "mine");
  test::write_text(dir.file("mine/notes.txt"), "keep me");
  EXPECT_THROW(export_viewer(scene, dir.file("mine")), Error);
  EXPECT_EQ(test::read_text(dir.file("mine/notes.txt")), "keep me");

  const std::string out = dir.file("again");
  export_viewer(scene, out);
  test::write_text(out + "/data/points_99_positions.js", "stale");
  export_viewer(scene, out);
  EXPECT_FALSE(fs::exists(out + "/data/points_99_positions.js"));
  EXPECT_TRUE(fs::exists(out + "/data/points_0_positions.js"));
}

TEST(ViewerScene, LoadsMasksDirViewCountAndMaskFilesInFileOrder) {
  test::TempDir dir;
  const test::SphereWall s = test::sphere_in_front_of_wall();
  write_ply(dir.file("scene.ply"), s.cloud);
  const std::size_t n = s.cloud.size();
  std::vector<std::uint8_t> mask(n);
  for (std::size_t i = 0; i < n; ++i) mask[i] = (i / 3) % 2;
  test::write_text(dir.file("mask.bits"), pack_mask_bits(mask));
  std::string counts;
  for (std::size_t i = 0; i < n; ++i) counts += std::to_string(i % 4) + "\n";
  test::write_text(dir.file("counts.txt"), counts);
  fs::create_directories(dir.path() / "masks");
  write_mask_file(dir.file("masks/view_0000.mask"), mask);
  nlohmann::json views = {{"views", {{{"file", "view_0000.mask"}, {"camera", nlohmann::json::parse(camera_to_json(s.camera))}}}}};
  test::write_text(dir.file("masks/views.json"), views.dump());

  ViewerSources sources;
  sources.cloud_path = dir.file("scene.ply");
  sources.mask_path = dir.file("mask.bits");
  sources.view_count_path = dir.file("counts.txt");
  sources.masks_dir = dir.file("masks");
  const ViewerScene scene = load_viewer_scene(sources);
  ASSERT_EQ(scene.cameras.size(), 1u);
  ASSERT_EQ(scene.given_mask.size(), n);
  ASSERT_EQ(scene.scalars.size(), 1u);
  for (std::size_t j = 0; j < n; ++j) {
    ASSERT_EQ(scene.given_mask[j], mask[scene.order[j]]);
    ASSERT_EQ(scene.scalars[0].values[j], static_cast<float>(scene.order[j] % 4));
  }
  ViewerWorkspace ws;
  EXPECT_EQ(handle_viewer_request(scene, ws, {"GET", "/api/cameras/0/mask", {}}).body, pack_mask_bits(scene.given_mask));

  // A views.json naming a file outside its folder, a mask of the wrong length, a bad count line.
  views["views"][0]["file"] = "../mask.bits";
  test::write_text(dir.file("masks/views.json"), views.dump());
  EXPECT_THROW(load_viewer_scene(sources), Error);
  sources.masks_dir.clear();
  test::write_text(dir.file("short.bits"), "\x01");
  sources.mask_path = dir.file("short.bits");
  EXPECT_THROW(load_viewer_scene(sources), Error);
  sources.mask_path.clear();
  test::write_text(dir.file("counts.txt"), "1\nx\n");
  try {
    load_viewer_scene(sources);
    ADD_FAILURE() << "a bad view count was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.where().line, 2);
  }
  sources.view_count_path.clear();
  sources.up = "sideways";
  EXPECT_THROW(load_viewer_scene(sources), Error);
}

}  // namespace
}  // namespace pointvis
