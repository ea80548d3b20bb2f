#pragma once
/// Scratch memory of the sparse solvers: large arrays on whole transparent huge pages, never
/// zero-filled on resize.
#include <cstddef>
#include <memory>
#include <new>
#include <utility>
#include <vector>

namespace genusmap::numeric {

namespace detail {
/// From this size on (bytes) scratch arrays are whole, aligned huge pages where the platform has
/// them (Linux's transparent huge pages in "madvise" mode, Debian's default).
inline constexpr std::size_t kHugePageScratch = std::size_t{1} << 20;
/// \pre bytes >= kHugePageScratch. \throw std::bad_alloc.
void* allocate_large_scratch(std::size_t bytes);
void deallocate_large_scratch(void* p, std::size_t bytes) noexcept;
}  // namespace detail

/// An allocator for arrays every element of which is written before it is read. Measured on
/// genusmap's 2-core VMs: the first touch of fresh 4 KiB pages costs about 3 ms per MB, 30x more
/// than with huge pages; a first 1M-face fair Morse function took 0.61 s with ordinary pages,
/// 0.38-0.49 s with huge ones.
template <class T>
struct ScratchAllocator {
  using value_type = T;

  ScratchAllocator() = default;
  template <class U>
  ScratchAllocator(const ScratchAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
    if (n * sizeof(T) >= detail::kHugePageScratch)
      return static_cast<T*>(detail::allocate_large_scratch(n * sizeof(T)));
    return std::allocator<T>().allocate(n);
  }
  void deallocate(T* p, std::size_t n) noexcept {
    if (n * sizeof(T) >= detail::kHugePageScratch) {
      detail::deallocate_large_scratch(p, n * sizeof(T));
      return;
    }
    std::allocator<T>().deallocate(p, n);
  }
  // Default-initialise: every element is written before it is read.
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  friend bool operator==(const ScratchAllocator&, const ScratchAllocator&) { return true; }
};

/// A vector on scratch memory: resize() leaves new elements uninitialised.
template <class T>
using ScratchArray = std::vector<T, ScratchAllocator<T>>;

}  // namespace genusmap::numeric
