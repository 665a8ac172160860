// Internal (src/io): the binary scalar types of the file formats (PLY, PCD, LAS), defined once:
// sizes, names, the one switch that turns a runtime type into a C++ type, and unaligned
// little/big-endian loads and stores. Header-only, so the loops built on it inline.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "pointvis/point_cloud.h"

namespace pointvis::binary {

/// ScalarType and the two 64-bit integer types PCD has (they read as float64 extras).
enum class Type : std::uint8_t { int8, uint8, int16, uint16, int32, uint32, int64, uint64, float32, float64 };

constexpr std::size_t size_of(Type t) {
  switch (t) {
    case Type::int8:
    case Type::uint8: return 1;
    case Type::int16:
    case Type::uint16: return 2;
    case Type::int32:
    case Type::uint32:
    case Type::float32: return 4;
    case Type::int64:
    case Type::uint64:
    case Type::float64: return 8;
  }
  return 0;
}

constexpr bool is_float(Type t) { return t == Type::float32 || t == Type::float64; }
constexpr bool is_integer(Type t) { return !is_float(t); }
constexpr bool is_signed_integer(Type t) {
  return t == Type::int8 || t == Type::int16 || t == Type::int32 || t == Type::int64;
}

constexpr Type type_of(ScalarType t) {
  switch (t) {
    case ScalarType::int8: return Type::int8;
    case ScalarType::uint8: return Type::uint8;
    case ScalarType::int16: return Type::int16;
    case ScalarType::uint16: return Type::uint16;
    case ScalarType::int32: return Type::int32;
    case ScalarType::uint32: return Type::uint32;
    case ScalarType::float32: return Type::float32;
    case ScalarType::float64: break;
  }
  return Type::float64;
}
constexpr std::size_t size_of(ScalarType t) { return size_of(type_of(t)); }
constexpr bool is_integer(ScalarType t) { return is_integer(type_of(t)); }

/// The ScalarType that holds every value of `t` exactly (64-bit integers: float64, which holds
/// them up to 2^53).
constexpr ScalarType scalar_type_of(Type t) {
  switch (t) {
    case Type::int8: return ScalarType::int8;
    case Type::uint8: return ScalarType::uint8;
    case Type::int16: return ScalarType::int16;
    case Type::uint16: return ScalarType::uint16;
    case Type::int32: return ScalarType::int32;
    case Type::uint32: return ScalarType::uint32;
    case Type::float32: return ScalarType::float32;
    case Type::int64:
    case Type::uint64:
    case Type::float64: break;
  }
  return ScalarType::float64;
}

/// "int8" ... "float64".
constexpr const char* name_of(Type t) {
  constexpr const char* kNames[] = {"int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "float32",
                                    "float64"};
  return kNames[static_cast<std::size_t>(t)];
}
constexpr const char* name_of(ScalarType t) { return name_of(type_of(t)); }

/// Calls f.template operator()<T>() with the C++ type of `t`: the one place a runtime type becomes
/// a compile-time one, so loops inside `f` have no per-value dispatch.
template <class F>
decltype(auto) with_type(Type t, F&& f) {
  switch (t) {
    case Type::int8: return f.template operator()<std::int8_t>();
    case Type::uint8: return f.template operator()<std::uint8_t>();
    case Type::int16: return f.template operator()<std::int16_t>();
    case Type::uint16: return f.template operator()<std::uint16_t>();
    case Type::int32: return f.template operator()<std::int32_t>();
    case Type::uint32: return f.template operator()<std::uint32_t>();
    case Type::int64: return f.template operator()<std::int64_t>();
    case Type::uint64: return f.template operator()<std::uint64_t>();
    case Type::float32: return f.template operator()<float>();
    case Type::float64: break;
  }
  return f.template operator()<double>();
}
template <class F>
decltype(auto) with_type(ScalarType t, F&& f) {
  return with_type(type_of(t), std::forward<F>(f));
}

/// with_type for the integer ScalarTypes alone (PLY list counts and indices), so that `f` need not
/// compile for floats; a float type is taken as uint32 (callers reject float lists first).
template <class F>
decltype(auto) with_integer_type(ScalarType t, F&& f) {
  return with_type(t, [&]<class T>() -> decltype(auto) {
    if constexpr (std::is_integral_v<T>) return f.template operator()<T>();
    else return f.template operator()<std::uint32_t>();
  });
}

template <class U>
constexpr U byte_swapped(U v) {
  if constexpr (sizeof(U) == 2) return __builtin_bswap16(v);
  else if constexpr (sizeof(U) == 4) return __builtin_bswap32(v);
  else if constexpr (sizeof(U) == 8) return __builtin_bswap64(v);
  else return v;
}

/// The unsigned integer of N bytes (1, 2, 4 or 8).
template <std::size_t N>
using UnsignedOfSize = std::conditional_t<N == 1, std::uint8_t,
                                          std::conditional_t<N == 2, std::uint16_t,
                                                             std::conditional_t<N == 4, std::uint32_t, std::uint64_t>>>;

/// One value of type T at `p` (any alignment); kSwap when the data's byte order is not ours.
template <class T, bool kSwap>
T load(const std::byte* p) {
  using U = UnsignedOfSize<sizeof(T)>;
  U bits;
  std::memcpy(&bits, p, sizeof bits);
  if constexpr (kSwap) bits = byte_swapped(bits);
  return std::bit_cast<T>(bits);
}
template <class T, bool kSwap>
void store(std::byte* p, T value) {
  using U = UnsignedOfSize<sizeof(T)>;
  U bits = std::bit_cast<U>(value);
  if constexpr (kSwap) bits = byte_swapped(bits);
  std::memcpy(p, &bits, sizeof bits);
}

inline constexpr bool kNativeBig = std::endian::native == std::endian::big;
template <class T>
T load_le(const std::byte* p) {
  return load<T, kNativeBig>(p);
}
template <class T>
void store_le(std::byte* p, T value) {
  store<T, kNativeBig>(p, value);
}
template <class T>
void append_le(std::vector<std::byte>& out, T value) {
  const std::size_t at = out.size();
  out.resize(at + sizeof(T));
  store_le(out.data() + at, value);
}

/// Whether `v` is a value of type `t`: integers whole and in range; float32 any value whose
/// magnitude a float holds (NaN and infinities included); float64 anything.
inline bool fits(ScalarType t, double v) {
  return with_type(t, [&]<class T>() {
    if constexpr (std::is_integral_v<T>)
      return v == std::trunc(v) && v >= static_cast<double>(std::numeric_limits<T>::min()) &&
             v <= static_cast<double>(std::numeric_limits<T>::max());
    else if constexpr (std::is_same_v<T, float>)
      return !std::isfinite(v) || std::fabs(v) <= static_cast<double>(std::numeric_limits<float>::max());
    else
      return true;
  });
}

}  // namespace pointvis::binary
