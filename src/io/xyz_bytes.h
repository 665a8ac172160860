// Internal: read_xyz over bytes already in memory, for the chunked reader (point_stream.cpp),
// which hands it blocks of whole lines, so that a file read in chunks follows read_xyz's rules.
#pragma once

#include <cstddef>
#include <span>
#include <string>

#include "pointvis/point_cloud.h"

namespace pointvis {

/// read_xyz (io.h) on `bytes`; `source` names them in errors, whose line numbers count from the
/// first of these bytes.
PointCloud read_xyz_bytes(std::span<const std::byte> bytes, const std::string& source);

}  // namespace pointvis
