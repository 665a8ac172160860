#include "core/huge_array.h"

#include <cstdint>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace pointvis::detail {
namespace {

constexpr std::size_t kHugePage = std::size_t{2} << 20;
// From a quarter of a huge page on, one huge page (one fault, 2 MiB cleared) costs less than the
// small pages' faults (128 of them at 512 KiB, about 10 us each on a VM); below, the block stays
// with the allocator.
constexpr std::size_t kMappedFrom = kHugePage / 4;
constexpr std::align_val_t kAlignment{64};

std::size_t mapped_length(std::size_t bytes) { return (bytes + kHugePage - 1) / kHugePage * kHugePage; }

}  // namespace

void* allocate_huge_storage(std::size_t bytes, bool& mapped) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (bytes >= kMappedFrom) {
    // Map one huge page more than needed, then give back what lies before the first 2 MiB
    // boundary and after the array: no kernel version's placement rule is relied on.
    const std::size_t length = mapped_length(bytes);
    void* raw = ::mmap(nullptr, length + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (raw != MAP_FAILED) {
      const auto begin = reinterpret_cast<std::uintptr_t>(raw);
      const std::uintptr_t aligned = (begin + kHugePage - 1) & ~std::uintptr_t{kHugePage - 1};
      if (aligned > begin) ::munmap(raw, aligned - begin);
      const std::uintptr_t tail = begin + length + kHugePage - (aligned + length);
      if (tail > 0) ::munmap(reinterpret_cast<void*>(aligned + length), tail);
      ::madvise(reinterpret_cast<void*>(aligned), length, MADV_HUGEPAGE);  // advice: failure changes only speed
      mapped = true;
      return reinterpret_cast<void*>(aligned);
    }
  }
#endif
  mapped = false;
  return ::operator new(bytes, kAlignment);
}

void release_huge_storage(void* data, std::size_t bytes, bool mapped) noexcept {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (mapped) {
    ::munmap(data, mapped_length(bytes));
    return;
  }
#endif
  (void)bytes;
  (void)mapped;
  ::operator delete(data, kAlignment);
}

}  // namespace pointvis::detail
