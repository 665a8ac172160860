// PLY vertex layouts against the reader's two binary paths (src/io/ply_read.cpp, issue 4): the
// one-pass copy for native float32 x/y/z[/nx/ny/nz] with uchar red/green/blue, and the general
// per-property decoding for everything else. Each file is encoded here from values the test
// chose, so the answer is known by construction and both paths must return it bit for bit; the
// checks must also fail on exactly the same vertex with the same message.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "test_support.h"

namespace pointvis {
namespace {

struct Property {
  std::string name;
  ScalarType type;
};

// Several 64 KiB blocks of records, and a count that is not a multiple of any block size.
constexpr std::size_t kPoints = 9001;

const char* ply_type(ScalarType t) {
  switch (t) {
    case ScalarType::uint8: return "uchar";
    case ScalarType::float32: return "float";
    case ScalarType::float64: return "double";
    case ScalarType::int16: return "short";
    default: return "int";
  }
}

// Value of property `name` for point i: distinct, exactly representable in float, never zero
// normals.
double value_of(const std::string& name, std::size_t i) {
  const double k = static_cast<double>(i);
  if (name == "x") return k * 0.25 - 1000.0;
  if (name == "y") return -k * 0.5 + 3.0;
  if (name == "z") return k * 0.125;
  if (name == "nx") return 0.0;  // zero components, but never all three
  if (name == "ny") return (i % 3 == 0) ? -0.0 : 1.0 / 1024.0 * static_cast<double>(i % 1000);
  if (name == "nz") return (i % 3 == 0) ? 1.0 : -0.5;
  if (name == "red") return static_cast<double>(i % 256);
  if (name == "green") return static_cast<double>((i / 256) % 256);
  if (name == "blue") return static_cast<double>((i * 7) % 256);
  return static_cast<double>(i % 5000) - 17.0;  // extras
}

template <class T>
void put(std::string& out, T v, bool big_endian) {
  char raw[sizeof(T)];
  std::memcpy(raw, &v, sizeof(T));
  if (big_endian != (std::endian::native == std::endian::big))
    for (std::size_t a = 0, b = sizeof(T) - 1; a < b; ++a, --b) std::swap(raw[a], raw[b]);
  out.append(raw, sizeof(T));
}

// A binary PLY of kPoints vertices with `properties` in this order; `value` gives each value.
template <class Value>
std::string encode(const std::vector<Property>& properties, bool big_endian, Value&& value) {
  std::string out = "ply\nformat ";
  out += big_endian ? "binary_big_endian" : "binary_little_endian";
  out += " 1.0\nelement vertex " + std::to_string(kPoints) + "\n";
  for (const Property& p : properties) out += std::string("property ") + ply_type(p.type) + " " + p.name + "\n";
  out += "end_header\n";
  for (std::size_t i = 0; i < kPoints; ++i)
    for (const Property& p : properties) {
      const double v = value(p.name, i);
      switch (p.type) {
        case ScalarType::uint8: put(out, static_cast<std::uint8_t>(static_cast<int>(v)), big_endian); break;  // via int: a negative value wraps, not UB
        case ScalarType::float32: put(out, static_cast<float>(v), big_endian); break;
        case ScalarType::float64: put(out, v, big_endian); break;
        case ScalarType::int16: put(out, static_cast<std::int16_t>(v), big_endian); break;
        default: put(out, static_cast<std::int32_t>(v), big_endian); break;
      }
    }
  return out;
}

std::string encode(const std::vector<Property>& properties, bool big_endian) {
  return encode(properties, big_endian, value_of);
}

std::span<const std::byte> as_bytes(const std::string& s) {
  return std::as_bytes(std::span<const char>(s.data(), s.size()));
}

bool has(const std::vector<Property>& properties, const std::string& name) {
  for (const Property& p : properties)
    if (p.name == name) return true;
  return false;
}

std::uint32_t bits(float v) { return std::bit_cast<std::uint32_t>(v); }

// The cloud read back holds exactly what was encoded (float bits, so -0 stays -0).
void expect_encoded(const std::vector<Property>& properties, const PointCloud& cloud, const std::string& label) {
  ASSERT_EQ(cloud.size(), kPoints) << label;
  const bool normals = has(properties, "nx");
  const bool colors = has(properties, "red");
  ASSERT_EQ(cloud.has_normals(), normals) << label;
  ASSERT_EQ(cloud.has_colors(), colors) << label;
  std::size_t extras = 0;
  for (const Property& p : properties)
    if (p.name.rfind("extra", 0) == 0) ++extras;
  ASSERT_EQ(cloud.extra.size(), extras) << label;
  for (std::size_t i = 0; i < kPoints; ++i) {
    const Vec3f p = cloud.positions[i];
    ASSERT_EQ(bits(p.x), bits(static_cast<float>(value_of("x", i)))) << label << " point " << i;
    ASSERT_EQ(bits(p.y), bits(static_cast<float>(value_of("y", i)))) << label << " point " << i;
    ASSERT_EQ(bits(p.z), bits(static_cast<float>(value_of("z", i)))) << label << " point " << i;
    if (normals) {
      const Vec3f n = cloud.normals[i];
      ASSERT_EQ(bits(n.x), bits(static_cast<float>(value_of("nx", i)))) << label << " normal " << i;
      ASSERT_EQ(bits(n.y), bits(static_cast<float>(value_of("ny", i)))) << label << " normal " << i;
      ASSERT_EQ(bits(n.z), bits(static_cast<float>(value_of("nz", i)))) << label << " normal " << i;
    }
    if (colors) {
      const Rgb8 want{static_cast<std::uint8_t>(value_of("red", i)), static_cast<std::uint8_t>(value_of("green", i)),
                      static_cast<std::uint8_t>(value_of("blue", i))};
      ASSERT_EQ(cloud.colors[i], want) << label << " colour " << i;
    }
    for (const ScalarAttribute& e : cloud.extra) ASSERT_EQ(e.values[i], value_of(e.name, i)) << label << " " << e.name;
  }
}

const ScalarType f32 = ScalarType::float32;
const ScalarType f64 = ScalarType::float64;
const ScalarType u8 = ScalarType::uint8;

struct Layout {
  const char* label;
  std::vector<Property> properties;
};

std::vector<Layout> layouts() {
  return {
      {"xyz", {{"x", f32}, {"y", f32}, {"z", f32}}},
      {"xyz normals", {{"x", f32}, {"y", f32}, {"z", f32}, {"nx", f32}, {"ny", f32}, {"nz", f32}}},
      {"xyz normals rgb",
       {{"x", f32}, {"y", f32}, {"z", f32}, {"nx", f32}, {"ny", f32}, {"nz", f32}, {"red", u8}, {"green", u8},
        {"blue", u8}}},
      {"xyz rgb", {{"x", f32}, {"y", f32}, {"z", f32}, {"red", u8}, {"green", u8}, {"blue", u8}}},
      {"rgb normals xyz (other order)",
       {{"red", u8}, {"green", u8}, {"blue", u8}, {"nx", f32}, {"ny", f32}, {"nz", f32}, {"x", f32}, {"y", f32},
        {"z", f32}}},
      {"with extras",
       {{"extra_a", f32}, {"x", f32}, {"y", f32}, {"z", f32}, {"nx", f32}, {"ny", f32}, {"nz", f32}, {"red", u8},
        {"green", u8}, {"blue", u8}, {"extra_b", ScalarType::int16}, {"alpha", u8}}},
      {"blue green red", {{"x", f32}, {"y", f32}, {"z", f32}, {"blue", u8}, {"green", u8}, {"red", u8}}},
      {"split xyz", {{"x", f32}, {"extra_c", f32}, {"y", f32}, {"z", f32}}},
      {"double xyz", {{"x", f64}, {"y", f64}, {"z", f64}, {"nx", f32}, {"ny", f32}, {"nz", f32}}},
      {"double normals", {{"x", f32}, {"y", f32}, {"z", f32}, {"nx", f64}, {"ny", f64}, {"nz", f64}}},
  };
}

TEST(PlyLayouts, EveryLayoutReadsBackWhatWasWrittenInBothByteOrders) {
  const test::TempDir dir;
  for (const Layout& layout : layouts())
    for (const bool big_endian : {false, true}) {
      const std::string label = std::string(layout.label) + (big_endian ? " big-endian" : " little-endian");
      const std::string file = encode(layout.properties, big_endian);
      expect_encoded(layout.properties, read_ply_bytes(as_bytes(file), "memory").points, label + " (bytes)");
      const std::string path = dir.file("layout.ply");
      write_file_atomic(path, file);
      expect_encoded(layout.properties, read_ply(path).points, label + " (file)");
      expect_encoded(layout.properties, read_point_cloud(path), label + " (read_point_cloud)");
    }
}

std::string message_of(const std::string& file) {
  try {
    read_ply_bytes(as_bytes(file), "memory");
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    return e.what();
  }
  ADD_FAILURE() << "expected Error(bad_input)";
  return {};
}

// An unusable vertex (PointCloud: a NaN or infinite coordinate keeps its slot; a NaN or zero
// normal becomes (0, 0, 0)) is read the same by the one-pass layout (little endian, native) and the
// general one (big endian: every value goes through the typed loads).
TEST(PlyLayouts, UnusableVerticesAreKeptTheSameByBothPaths) {
  const std::vector<Property> full = layouts()[2].properties;
  struct Defect {
    const char* name;
    std::size_t vertex;
    std::string property;
    double value;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const Defect defects[] = {
      {"NaN y", 7000, "y", nan},
      {"+Inf x", 0, "x", inf},
      {"-Inf z", kPoints - 1, "z", -inf},
      {"NaN nz", 4321, "nz", nan},
      {"zero normal", 2500, "", 0.0},
  };
  for (const Defect& d : defects) {
    auto value = [&](const std::string& name, std::size_t i) {
      if (i == d.vertex && (name == d.property || (d.property.empty() && (name == "nx" || name == "ny"))))
        return name == "ny" ? -0.0 : d.value;
      if (i == d.vertex && d.property.empty() && name == "nz") return 0.0;
      return value_of(name, i);
    };
    const PointCloud fast = read_ply_bytes(as_bytes(encode(full, false, value)), "memory").points;
    const PointCloud general = read_ply_bytes(as_bytes(encode(full, true, value)), "memory").points;
    ASSERT_EQ(fast.size(), static_cast<std::size_t>(kPoints)) << d.name;
    ASSERT_EQ(general.size(), fast.size()) << d.name;
    EXPECT_EQ(std::memcmp(fast.positions.data(), general.positions.data(), fast.size() * sizeof(Vec3f)), 0) << d.name;
    EXPECT_EQ(fast.normals, general.normals) << d.name;
    const bool position_defect = d.property == "x" || d.property == "y" || d.property == "z";
    EXPECT_EQ(is_usable_position(fast.positions[d.vertex]), !position_defect) << d.name;
    if (!position_defect) {
      EXPECT_EQ(fast.normals[d.vertex], (Vec3f{0, 0, 0})) << d.name;  // "no normal"
    }
    EXPECT_TRUE(is_usable_normal(fast.normals[d.vertex == 0 ? 1 : d.vertex - 1])) << d.name;  // a neighbour is intact
  }
}

TEST(PlyLayouts, TruncatedOnePassLayoutIsAnError) {
  const std::string file = encode(layouts()[2].properties, false);
  for (const std::size_t cut : {std::size_t{1}, std::size_t{26}, std::size_t{27 * 5000}}) {
    const std::string truncated = file.substr(0, file.size() - cut);
    const std::string message = message_of(truncated);
    EXPECT_NE(message.find("truncated"), std::string::npos) << cut << ": " << message;
  }
}

TEST(PlyFileView, MissingFolderAndEmptyFilesFailAsBeforeThroughReadPly) {
  const test::TempDir dir;
  for (const std::string& path : {dir.file("missing.ply"), dir.path().string()}) {
    try {
      read_ply(path);
      ADD_FAILURE() << "expected Error for " << path;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::bad_input);
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  }
  write_file_atomic(dir.file("empty.ply"), std::string());
  try {
    read_ply(dir.file("empty.ply"));
    ADD_FAILURE() << "expected Error for an empty file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pointvis
