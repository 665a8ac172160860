// Internal (src/io): what every writer checks before it writes a byte, defined once. Each throws
// Error(bad_argument) naming the attribute and the problem.
#pragma once

#include <cstddef>
#include <span>
#include <string_view>

#include "pointvis/point_cloud.h"

namespace pointvis::write_checks {

/// `normals` and `colors` are counts of those arrays: each must be 0 or `points`.
void check_lengths(std::size_t points, std::size_t normals, std::size_t colors);

/// How a format names its per-point values.
struct NameRules {
  const char* what;                            ///< "a PLY property name", "a PCD field name"
  std::span<const std::string_view> reserved;  ///< names its reader gives a meaning to
  bool ignore_case = false;                    ///< its reader matches them in any case
};

/// Every extra has one value per point, each fitting its type; a name that is non-empty,
/// printable and without blanks, not reserved, not repeated; and no extras r, g and b together,
/// which every reader takes for colours.
void check_extras(std::span<const ScalarAttribute> extra, std::size_t points, const NameRules& rules);

}  // namespace pointvis::write_checks
