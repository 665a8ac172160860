// The writers' checks (src/io/write_checks.h).
#include "write_checks.h"

#include <algorithm>
#include <cctype>
#include <string>
#include <unordered_set>

#include "binary_types.h"
#include "pointvis/error.h"
#include "text_scan.h"

namespace pointvis::write_checks {

void check_lengths(std::size_t points, std::size_t normals, std::size_t colors) {
  for (const auto& [count, what] : {std::pair{normals, "normals"}, std::pair{colors, "colors"}})
    if (count != 0 && count != points)
      throw_bad_argument(std::to_string(count) + " " + what + " for " + std::to_string(points) +
                         " points; expected one per point or none");
}

void check_extras(std::span<const ScalarAttribute> extra, std::size_t points, const NameRules& rules) {
  const auto key = [&](std::string_view name) {
    std::string k(name);
    if (rules.ignore_case)
      for (char& c : k) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return k;
  };
  std::unordered_set<std::string> names;
  for (const ScalarAttribute& a : extra) {
    const std::string shown = text::quoted(a.name);
    if (a.values.size() != points)
      throw_bad_argument("extra attribute " + shown + " has " + std::to_string(a.values.size()) + " values for " +
                         std::to_string(points) + " points; expected one per point");
    const bool printable = !a.name.empty() && std::all_of(a.name.begin(), a.name.end(), [](char c) {
      return static_cast<unsigned char>(c) > 0x20 && static_cast<unsigned char>(c) < 0x7F;
    });
    if (!printable)
      throw_bad_argument("extra attribute name " + shown + " is not " + rules.what +
                         "; expected printable characters without spaces");
    const std::string k = key(a.name);
    if (std::any_of(rules.reserved.begin(), rules.reserved.end(), [&](std::string_view r) { return key(r) == k; }))
      throw_bad_argument("extra attribute name " + shown + " is reserved for a standard property");
    if (!names.insert(k).second)
      throw_bad_argument("two extra attributes are named " + shown + "; expected unique names");
    for (std::size_t i = 0; i < points; ++i)
      if (!binary::fits(a.type, a.values[i]))
        throw_bad_argument("extra attribute " + shown + " value " + text::number_text(a.values[i]) + " at point " +
                           std::to_string(i) + " cannot be stored as " + binary::name_of(a.type) +
                           "; expected a value of that type");
  }
  if (names.count(key("r")) && names.count(key("g")) && names.count(key("b")))
    throw_bad_argument("extra attributes 'r', 'g', 'b' together would read back as colors; rename one");
}

}  // namespace pointvis::write_checks
