// ZeroedArray<T>: a fixed-size array for the model's large host arrays (the
// voxel memory's contents, per-burst tables), zero when made, backed by
// transparent huge pages.
//
// Why huge pages: a 256³ frame touches ~50 MB of such arrays, and with 4 KiB
// pages every first touch is a page fault (a kernel entry, ~12 k of them a
// frame), and their random accesses miss the TLB. Debian's default THP mode is
// "madvise": only regions that ask get 2 MiB pages. Measured on the 256³ vp500
// frame: ~10 % of the simulation time (docs/benchmarks.md).
// Why zero from the kernel: an anonymous mapping is zero already, so a fill of
// zeros (a std::vector's value-initialisation) is a pass over the array for
// nothing (48 MB before a 256³ frame). Users encode "none" as 0.
// The hint changes nothing else: without huge pages (THP off, or none free)
// the memory is the same, only slower.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <type_traits>
#include <utility>

namespace vpsim::sim {

template <class T>
class ZeroedArray {
  // All-zero bytes must be a valid T, its value "zero", with nothing to construct or destroy.
  static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_destructible_v<T>);

 public:
  static constexpr size_t kHugePage = size_t(2) << 20;  // x86-64's huge page; smaller blocks use the heap

  ZeroedArray() = default;
  explicit ZeroedArray(size_t n) : size_(n) {
    if (n == 0) return;
    if (n > (std::numeric_limits<size_t>::max() - kHugePage) / sizeof(T)) throw std::bad_array_new_length();
    if (!huge()) {
      data_ = static_cast<T*>(std::calloc(n, sizeof(T)));
      if (!data_) throw std::bad_alloc();
      return;
    }
    // Over-map by a huge page less a page, so an aligned start exists; the rest is unmapped.
    const size_t bytes = mapped_bytes(), span = bytes + kHugePage;
    void* p = ::mmap(nullptr, span, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    auto* base = static_cast<char*>(p);
    char* start = base + (kHugePage - reinterpret_cast<uintptr_t>(base) % kHugePage) % kHugePage;
    if (start != base) ::munmap(base, size_t(start - base));
    if (char* end = start + bytes; end != base + span) ::munmap(end, size_t(base + span - end));
    ::madvise(start, bytes, MADV_HUGEPAGE);  // a hint: failing only costs speed
    data_ = reinterpret_cast<T*>(start);
  }
  ZeroedArray(const ZeroedArray&) = delete;
  ZeroedArray& operator=(const ZeroedArray&) = delete;
  ZeroedArray(ZeroedArray&& o) noexcept : data_(std::exchange(o.data_, nullptr)), size_(std::exchange(o.size_, 0)) {}
  ZeroedArray& operator=(ZeroedArray&& o) noexcept {
    if (this != &o) {
      release();
      data_ = std::exchange(o.data_, nullptr);
      size_ = std::exchange(o.size_, 0);
    }
    return *this;
  }
  ~ZeroedArray() { release(); }

  T* data() { return data_; }
  const T* data() const { return data_; }
  size_t size() const { return size_; }
  T& operator[](size_t i) { return data_[i]; }
  const T& operator[](size_t i) const { return data_[i]; }
  // Whether the array lives in its own mapping, aligned to a huge page.
  bool huge() const { return size_ * sizeof(T) >= kHugePage; }

 private:
  size_t mapped_bytes() const { return (size_ * sizeof(T) + kHugePage - 1) / kHugePage * kHugePage; }
  void release() {
    if (!data_) return;
    if (huge())
      ::munmap(data_, mapped_bytes());
    else
      std::free(data_);
    data_ = nullptr;
  }

  T* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace vpsim::sim
