#include "core/median.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace pointvis::detail {
namespace {

TEST(MedianOfPositive, CountsOnlyPositiveMeasurements) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // Positive: 1, 2, 3, 5, 8 -> 3. The zeros, the negative value and the NaN carry no measurement.
  const std::vector<float> values{0, 8, nan, 2, 0, -4, 5, 1, 3, 0};
  EXPECT_EQ(median_of_positive(values), 3.0);
  EXPECT_EQ(median_of_positive(std::vector<float>{0, 0, nan}), 0.0);
  EXPECT_EQ(median_of_positive(std::vector<float>{}), 0.0);
  // An even count: the upper of the two middle values.
  EXPECT_EQ(median_of_positive(std::vector<float>{4, 1, 3, 2}), 3.0);
}

TEST(MedianOfPositive, IsTheSameWhateverTheOrder) {
  std::vector<float> values;
  for (int i = 0; i < 1001; ++i) values.push_back(static_cast<float>((i * 7919) % 1001) * 0.25f);
  const double median = median_of_positive(values);
  // 1000 positive values 0.25 ... 250: the upper middle is the 501st, 125.25.
  EXPECT_EQ(median, 125.25);
  std::reverse(values.begin(), values.end());
  EXPECT_EQ(median_of_positive(values), median);
  std::sort(values.begin(), values.end());
  EXPECT_EQ(median_of_positive(values), median);
}

}  // namespace
}  // namespace pointvis::detail
