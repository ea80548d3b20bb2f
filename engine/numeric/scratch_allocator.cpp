#include "scratch_allocator.h"

#include <cstdint>

// Huge pages on Linux; not under AddressSanitizer, which checks only the heap.
#if defined(__linux__) && !defined(__SANITIZE_ADDRESS__)
#include <sys/mman.h>
#if defined(MADV_HUGEPAGE)
#define GENUSMAP_HUGE_PAGES 1
#endif
#endif

namespace genusmap::numeric::detail {

namespace {

#if defined(GENUSMAP_HUGE_PAGES)
constexpr std::size_t kHugePage = std::size_t{2} << 20;

std::size_t mapped_bytes(std::size_t bytes) { return (bytes + kHugePage - 1) / kHugePage * kHugePage; }
#endif

}  // namespace

void* allocate_large_scratch(std::size_t bytes) {
#if defined(GENUSMAP_HUGE_PAGES)
  // Map one huge page more than needed and trim to a huge-page-aligned run of whole pages.
  const std::size_t whole = mapped_bytes(bytes);
  void* p = mmap(nullptr, whole + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) throw std::bad_alloc();
  char* const base = static_cast<char*>(p);
  char* const aligned = base + (kHugePage - reinterpret_cast<std::uintptr_t>(base) % kHugePage) % kHugePage;
  if (aligned > base) munmap(base, std::size_t(aligned - base));
  if (base + kHugePage > aligned) munmap(aligned + whole, std::size_t(base + kHugePage - aligned));
  madvise(aligned, whole, MADV_HUGEPAGE);  // advice only: failure leaves ordinary pages
  return aligned;
#else
  return ::operator new(bytes);
#endif
}

void deallocate_large_scratch(void* p, std::size_t bytes) noexcept {
#if defined(GENUSMAP_HUGE_PAGES)
  munmap(p, mapped_bytes(bytes));
#else
  ::operator delete(p, bytes);
#endif
}

}  // namespace genusmap::numeric::detail
