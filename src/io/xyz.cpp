// XYZ text clouds (format in include/pointvis/io.h). Reading is read_text_columns' automatic mode
// (text_columns.cpp), so .xyz, .txt and .csv files follow one set of rules; this file writes them.
//
// Six columns are written as `x y z nx ny nz` and read back so: a file does not say whether its last
// three columns are a normal or a colour, and guessing from the values would read the same file
// differently when one line changes. Colours therefore need the nine-column form.
#include <charconv>
#include <cstddef>
#include <string>
#include <system_error>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "text_scan.h"

namespace pointvis {
void write_xyz(const std::string& path, const PointCloud& cloud) {
  validate_point_cloud(view(cloud), path);
  if (cloud.has_colors() && !cloud.has_normals())
    throw_bad_argument(path + ": XYZ text cannot hold colours without normals (6 columns are read as x y z nx ny nz)"
                              "; write PLY instead, or give the cloud normals");
  std::string out;
  out.reserve(cloud.size() * (cloud.has_normals() ? 72 : 36));
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    text::append_position(out, cloud, i);  // world coordinates in double for a cloud with an origin
    if (cloud.has_normals()) {
      const Vec3f n = cloud.normals[i];
      out += ' ';
      text::append_triple(out, n.x, n.y, n.z);
    }
    if (cloud.has_colors()) {
      const Rgb8 c = cloud.colors[i];
      for (unsigned channel : {c.r, c.g, c.b}) {
        out += ' ';
        text::append_number(out, channel);
      }
    }
    out += '\n';
  }
  write_file_atomic(path, out);
}

}  // namespace pointvis
