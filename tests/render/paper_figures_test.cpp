// write_paper_figures: five figures per model, stats.json and index.html that refer to them; a
// failure half-way leaves a record of what was drawn and no page.
#include "pointvis/render.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "pointvis/io.h"
#include "test_support.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;

TEST(PaperFigures, FiveFiguresPerModelAndAPageThatShowsThem) {
  test::TempDir dir;
  const std::vector<std::string> inputs{"ball.ply", "ball.xyz"};  // one stem twice: names stay unique
  const std::vector<PointCloud> clouds{test::random_sphere({0, 0, 0}, 1, 3000, 3), test::random_sphere({0, 0, 0}, 1, 2000, 4)};
  FiguresSettings settings;
  settings.width = settings.height = 96;
  const PaperFiguresReport r = write_paper_figures(inputs, clouds, settings, dir.file("out"));
  ASSERT_EQ(r.models.size(), 2u);
  EXPECT_EQ(r.models[0].name, "ball");
  EXPECT_EQ(r.models[1].name, "ball_2");
  const std::string html = test::read_text(dir.file("out/index.html"));
  for (const PaperFiguresModel& m : r.models) {
    ASSERT_EQ(m.figures.size(), 5u);
    for (const PaperFigure& f : m.figures) {
      const Image image = read_image(dir.file("out/" + f.file));
      EXPECT_EQ(image.width, 96);
      EXPECT_NE(html.find("src=\"" + f.file + "\""), std::string::npos) << f.file;
    }
    // Figure 1 has no depth stage: nothing is depth- or window-hidden; Figure 8 fills gaps.
    EXPECT_EQ(m.figures[0].stats.depth_hidden, 0u);
    EXPECT_GT(m.figures[1].stats.depth_hidden, 0u);
    EXPECT_EQ(m.figures[4].gaps, GapMode::fill);
  }
  const nlohmann::json stats = nlohmann::json::parse(test::read_text(dir.file("out/stats.json")));
  EXPECT_TRUE(stats.at("complete").get<bool>());
  EXPECT_EQ(stats.at("models").size(), 2u);
}

TEST(PaperFigures, AFailureLeavesARecordAndNoPage) {
  test::TempDir dir;
  const std::vector<std::string> inputs{"a.ply", "b.ply"};
  const std::vector<PointCloud> clouds{test::random_sphere({0, 0, 0}, 1, 1000, 3), test::random_sphere({0, 0, 0}, 1, 1000, 4)};
  fs::create_directories(dir.file("out/b_fig6.png"));  // the second model's third figure cannot be written
  FiguresSettings settings;
  settings.width = settings.height = 64;
  test::expect_error(ErrorKind::write_failed, [&] { write_paper_figures(inputs, clouds, settings, dir.file("out")); });
  EXPECT_FALSE(fs::exists(dir.file("out/index.html")));
  const nlohmann::json stats = nlohmann::json::parse(test::read_text(dir.file("out/stats.json")));
  EXPECT_FALSE(stats.at("complete").get<bool>());
  EXPECT_EQ(stats.at("models").size(), 1u);
  EXPECT_NE(stats.at("error").get<std::string>().find("b_fig6.png"), std::string::npos);
  // An empty cloud is refused before anything is drawn.
  test::expect_error(ErrorKind::bad_input, [&] {
    write_paper_figures(std::vector<std::string>{"e.ply"}, std::vector<PointCloud>(1), settings, dir.file("e"));
  });
  EXPECT_FALSE(fs::exists(dir.file("e/index.html")));
}

}  // namespace
}  // namespace pointvis
