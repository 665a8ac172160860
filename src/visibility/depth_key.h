// Internal: the 64-bit (depth, index) keys of the point depth buffer.
#pragma once

#include <bit>
#include <cstdint>
#include <span>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/error.h"
#include "pointvis/visibility.h"

namespace pointvis {

inline constexpr std::uint64_t kEmptyDepthKey = ~std::uint64_t{0};

/// `depth` must be positive (the projection guarantees z > 0).
inline std::uint64_t make_depth_key(float depth, std::uint32_t index) {
  return (static_cast<std::uint64_t>(std::bit_cast<std::uint32_t>(depth)) << 32) | index;
}
inline float depth_of_key(std::uint64_t key) { return std::bit_cast<float>(static_cast<std::uint32_t>(key >> 32)); }
inline std::uint32_t index_of_key(std::uint64_t key) { return static_cast<std::uint32_t>(key); }

/// One key per pixel, kEmptyDepthKey where no candidate point lands.
std::vector<std::uint64_t> build_depth_keys(const Camera& camera, std::span<const Vec3f> positions,
                                            std::span<const std::uint8_t> candidates);
DepthBuffer depth_buffer_from_keys(int width, int height, std::span<const std::uint64_t> keys);

}  // namespace pointvis
