#pragma once
// Replaces the global operator new/delete of the one test binary that includes this header (in
// exactly one translation unit) with versions that count every heap allocation, for tests that
// prove a hot loop allocates nothing. Combine with Eigen::internal::set_is_malloc_allowed(false).

#include <atomic>
#include <cstdlib>
#include <new>

namespace xcsfarm::testing {
inline std::atomic<long> g_heap_allocations{0};
// Heap allocations made through operator new since the program started.
inline long heap_allocations() {
  return g_heap_allocations.load(std::memory_order_relaxed);
}
}  // namespace xcsfarm::testing

// GCC cannot see that these malloc/free pairs belong together.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  xcsfarm::testing::g_heap_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
#pragma GCC diagnostic pop
