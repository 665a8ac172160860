// Internal: the wall time the library's stats report (the ms_* fields), in milliseconds.
#pragma once

#include <chrono>

namespace pointvis {

/// Milliseconds since `t0`, a time of std::chrono::steady_clock (never set back, unlike the
/// system clock).
inline double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace pointvis
