// Internal: las_read.cpp's header parser and origin rule, for the chunked reader
// (point_stream.cpp), which decodes LAS point records itself without holding the file. Sharing
// them means a file read in chunks is checked and positioned exactly as read_las does it.
#pragma once

#include <cstddef>
#include <span>
#include <string>

#include "pointvis/scan_io.h"

namespace pointvis {

/// read_las's header checks on the first bytes of a file: `head` must hold the header and the
/// VLRs, i.e. the bytes before the point data (fewer is reported as a truncated file). Throws
/// Error(bad_input) as read_las does, LAZ included.
LasHeaderInfo parse_las_header(std::span<const std::byte> head, const std::string& source);

/// LasData::origin's rule for one axis, from the smallest and largest world coordinate on it.
double las_origin_for_axis(double lowest, double highest, double scale);

/// The refusal read_las gives a .laz path.
[[noreturn]] void throw_laz_unsupported(const std::string& path);

}  // namespace pointvis
