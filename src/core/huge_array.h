// Internal: an uninitialised array of plain values whose large storage is its own anonymous
// mapping, 2 MiB-aligned and a whole number of 2 MiB long, with transparent huge pages advised
// before its first touch.
//
// Why not std::vector with huge_pages.h's advice: glibc puts a large block 16 bytes into a
// mapping of its own and writes its header there, so the first 2 MiB of the block is faulted in
// 4 KiB pages before any advice can be given, and its end is rarely on a 2 MiB boundary either.
// For the per-point and per-pixel scratch of one view of 10^6 points at 1024 x 1024 (about 40
// MB) that left some 3000 page faults, each a trap to the hypervisor on a VM. Here every 2 MiB of
// the array is one fault where the kernel grants huge pages, and where it does not (THP off,
// memory fragmented, another OS) the array works the same with small pages.
#pragma once

#include <algorithm>
#include <cstddef>
#include <type_traits>
#include <utility>

namespace pointvis::detail {

/// Storage of `bytes` bytes (> 0) for the array below, and its release.
void* allocate_huge_storage(std::size_t bytes, bool& mapped);
void release_huge_storage(void* data, std::size_t bytes, bool mapped) noexcept;

template <class T>
class HugeArray {
  static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_destructible_v<T>);

 public:
  HugeArray() = default;
  HugeArray(const HugeArray&) = delete;
  HugeArray& operator=(const HugeArray&) = delete;
  HugeArray(HugeArray&& other) noexcept { swap(other); }
  HugeArray& operator=(HugeArray&& other) noexcept {
    HugeArray(std::move(other)).swap(*this);
    return *this;
  }
  ~HugeArray() { clear(); }

  /// n entries, their values unspecified; keeps the storage when it holds n or more.
  void resize_for_overwrite(std::size_t n) {
    if (n > capacity_) {
      clear();
      data_ = static_cast<T*>(allocate_huge_storage(n * sizeof(T), mapped_));
      capacity_ = n;
    }
    size_ = n;
  }
  /// n entries, each `value`.
  void assign(std::size_t n, T value) {
    resize_for_overwrite(n);
    std::fill(data_, data_ + n, value);
  }
  /// No entries and no storage.
  void clear() noexcept {
    if (data_ != nullptr) release_huge_storage(data_, capacity_ * sizeof(T), mapped_);
    data_ = nullptr;
    size_ = capacity_ = 0;
  }

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  std::size_t bytes_held() const { return capacity_ * sizeof(T); }
  T* data() { return data_; }
  const T* data() const { return data_; }
  T* begin() { return data_; }
  T* end() { return data_ + size_; }
  const T* begin() const { return data_; }
  const T* end() const { return data_ + size_; }
  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }

 private:
  void swap(HugeArray& other) noexcept {
    std::swap(data_, other.data_);
    std::swap(size_, other.size_);
    std::swap(capacity_, other.capacity_);
    std::swap(mapped_, other.mapped_);
  }

  T* data_ = nullptr;
  std::size_t size_ = 0, capacity_ = 0;
  bool mapped_ = false;
};

}  // namespace pointvis::detail
