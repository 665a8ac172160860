// Scores on hand-made masks and hand-placed points, every count derived in the comments.
#include "pointvis/eval.h"

#include <gtest/gtest.h>

#include "pointvis/error.h"
#include "test_support.h"

namespace pointvis {
namespace {

TEST(Scores, ConfusionCountsOfAHandMadeMask) {
  //                                         tp fp fn tn tp fn fp
  const std::vector<std::uint8_t> predicted{1, 1, 0, 0, 1, 0, 1};
  const std::vector<std::uint8_t> truth{1, 0, 1, 0, 1, 1, 0};
  const VisibilityScores s = score_visibility(predicted, truth);
  EXPECT_EQ(s.true_positives, 2u);
  EXPECT_EQ(s.false_positives, 2u);
  EXPECT_EQ(s.false_negatives, 2u);
  EXPECT_EQ(s.true_negatives, 1u);
  EXPECT_DOUBLE_EQ(s.precision, 0.5);  // 2 / (2 + 2)
  EXPECT_DOUBLE_EQ(s.recall, 0.5);     // 2 / (2 + 2)
  EXPECT_DOUBLE_EQ(s.f1, 0.5);
  EXPECT_DOUBLE_EQ(s.accuracy, 3.0 / 7.0);
}

TEST(Scores, PrecisionAndRecallDifferAndF1IsTheirHarmonicMean) {
  const std::vector<std::uint8_t> predicted{1, 1, 1, 1, 0};
  const std::vector<std::uint8_t> truth{1, 1, 1, 0, 0};  // tp 3, fp 1, fn 0, tn 1
  const VisibilityScores s = score_visibility(predicted, truth);
  EXPECT_DOUBLE_EQ(s.precision, 0.75);
  EXPECT_DOUBLE_EQ(s.recall, 1.0);
  EXPECT_DOUBLE_EQ(s.f1, 2 * 0.75 / 1.75);
  EXPECT_DOUBLE_EQ(s.accuracy, 0.8);
}

TEST(Scores, EmptyCasesAreDefined) {
  const std::vector<std::uint8_t> none{0, 0, 0}, all{1, 1, 1};
  // Nothing predicted, nothing visible: a perfect answer.
  VisibilityScores s = score_visibility(none, none);
  EXPECT_DOUBLE_EQ(s.precision, 1);
  EXPECT_DOUBLE_EQ(s.recall, 1);
  EXPECT_DOUBLE_EQ(s.f1, 1);
  EXPECT_DOUBLE_EQ(s.accuracy, 1);
  // Nothing predicted, all visible: no false claim (precision 1), nothing found (recall 0).
  s = score_visibility(none, all);
  EXPECT_DOUBLE_EQ(s.precision, 1);
  EXPECT_DOUBLE_EQ(s.recall, 0);
  EXPECT_DOUBLE_EQ(s.f1, 0);
  // All predicted, none visible: precision 0, recall 1 (nothing to find), F1 0.
  s = score_visibility(all, none);
  EXPECT_DOUBLE_EQ(s.precision, 0);
  EXPECT_DOUBLE_EQ(s.recall, 1);
  EXPECT_DOUBLE_EQ(s.f1, 0);
  EXPECT_DOUBLE_EQ(s.accuracy, 0);
  s = score_visibility({}, {});
  EXPECT_DOUBLE_EQ(s.f1, 1);
  EXPECT_DOUBLE_EQ(s.accuracy, 1);
  EXPECT_THROW(score_visibility(none, std::vector<std::uint8_t>{1}), Error);
}

TEST(Scores, PixelScoresOfHandPlacedPoints) {
  const Camera camera = test::look_at({0, 0, 10}, {0, 0, 0}, 20, 20);
  // A point at the centre of pixel (x, y), at camera depth z.
  auto at = [&](int x, int y, double z) { return to_float(unproject(camera, x + 0.5, y + 0.5, z)); };
  std::vector<Vec3f> positions;
  std::vector<std::uint8_t> predicted, truth;
  auto add = [&](Vec3f p, int pred, int true_visible) {
    positions.push_back(p);
    predicted.push_back(static_cast<std::uint8_t>(pred));
    truth.push_back(static_cast<std::uint8_t>(true_visible));
  };
  add(at(2, 2, 9), 1, 1);    // A: displays a truly visible point
  add(at(2, 2, 11), 0, 0);   //    (hidden point behind it, not predicted)
  add(at(5, 5, 9), 0, 1);    // B: the visible point is missed ...
  add(at(5, 5, 11), 1, 0);   //    ... and the hidden one behind it displayed: a point seen through a gap
  add(at(8, 8, 9), 1, 1);    // C: two truly visible points, one predicted
  add(at(8, 8, 9.1), 0, 1);
  add(at(11, 11, 9), 1, 0);  // D: a predicted point nothing visible backs
  add(at(14, 14, 12), 1, 0); // E: two predicted; the nearer (truly visible) one is displayed
  add(at(14, 14, 9), 1, 1);
  add({0, 0, 20}, 1, 1);     // behind the eye: in no pixel, counted nowhere
  const PixelScores s = score_pixels(camera, positions, predicted, truth);
  EXPECT_EQ(s.displayed_pixels, 5u);   // A B C D E
  EXPECT_EQ(s.displayed_visible, 3u);  // A C E
  EXPECT_EQ(s.covered_pixels, 4u);     // A B C E
  EXPECT_EQ(s.truly_visible, 5u);      // points 0 2 4 5 8
  EXPECT_DOUBLE_EQ(s.pixel_precision, 3.0 / 5.0);
  EXPECT_DOUBLE_EQ(s.pixel_recall, 3.0 / 4.0);
  EXPECT_DOUBLE_EQ(s.recall_ceiling, 4.0 / 5.0);
  EXPECT_DOUBLE_EQ(s.density, 5.0 / 4.0);
}

TEST(Scores, PixelScoresOfNothing) {
  const Camera camera = test::look_at({0, 0, 10}, {0, 0, 0}, 8, 8);
  const std::vector<Vec3f> positions{{0, 0, 0}};
  const std::vector<std::uint8_t> zero{0};
  const PixelScores s = score_pixels(camera, positions, zero, zero);
  EXPECT_EQ(s.displayed_pixels, 0u);
  EXPECT_DOUBLE_EQ(s.pixel_precision, 1);
  EXPECT_DOUBLE_EQ(s.pixel_recall, 1);
  EXPECT_DOUBLE_EQ(s.recall_ceiling, 1);
  EXPECT_DOUBLE_EQ(s.density, 0);
  EXPECT_THROW(score_pixels(camera, positions, zero, std::vector<std::uint8_t>{}), Error);
}

}  // namespace
}  // namespace pointvis
