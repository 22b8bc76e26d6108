// HostArray<T>: a std::vector for the model's large host arrays (the voxel
// memory's contents, per-burst tables), backed by transparent huge pages.
//
// Why: a 256³ frame touches ~100 MB of such arrays for the first time as it
// runs, and with 4 KiB pages every first touch is a page fault (a kernel
// entry, ~37 k of them a frame), and their random accesses miss the TLB.
// Debian's default THP mode is "madvise": only regions that ask get 2 MiB
// pages. Measured on the 256³ vp500 frame: ~10 % of the simulation time
// (docs/benchmarks.md). The hint changes nothing else: without huge pages
// (THP off, or none free) the memory is the same, only slower.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdlib>
#include <limits>
#include <memory>
#include <new>
#include <vector>

namespace vpsim::sim {

template <class T>
struct HugePageAllocator {
  using value_type = T;
  static constexpr size_t kHugePage = size_t(2) << 20;  // x86-64's huge page; smaller blocks use the heap

  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}

  T* allocate(size_t n) {
    if (n > std::numeric_limits<size_t>::max() / sizeof(T) - kHugePage) throw std::bad_array_new_length();
    if (!huge(n)) return std::allocator<T>().allocate(n);
    const size_t bytes = rounded(n);
    void* p = std::aligned_alloc(kHugePage, bytes);
    if (!p) throw std::bad_alloc();
    ::madvise(p, bytes, MADV_HUGEPAGE);  // a hint: failing only costs speed
    return static_cast<T*>(p);
  }
  void deallocate(T* p, size_t n) noexcept {
    if (huge(n))
      std::free(p);
    else
      std::allocator<T>().deallocate(p, n);
  }
  template <class U>
  bool operator==(const HugePageAllocator<U>&) const noexcept {
    return true;
  }

 private:
  static bool huge(size_t n) { return n * sizeof(T) >= kHugePage; }
  static size_t rounded(size_t n) { return (n * sizeof(T) + kHugePage - 1) / kHugePage * kHugePage; }
};

template <class T>
using HostArray = std::vector<T, HugePageAllocator<T>>;

}  // namespace vpsim::sim
