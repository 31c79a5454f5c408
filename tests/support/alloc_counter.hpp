// Counts the heap allocations of a test executable, so that "allocates nothing once warmed up"
// is a test and not a sentence. Including this header REPLACES the global operator new and
// delete of the executable: include it in exactly one .cpp file of the executable (each test
// file is an executable of its own).
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

namespace pfs_test {

inline std::atomic<long long> g_allocations{0};

/// Every allocation through operator new so far, on every thread. Compare two readings around
/// the code under test.
inline long long allocation_count() { return g_allocations.load(std::memory_order_relaxed); }

}  // namespace pfs_test

// The replacements pair malloc with free on purpose; GCC cannot see that through new/delete and
// warns at the call sites.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t n) {
  pfs_test::g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return ::operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  pfs_test::g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept {
  return ::operator new(n, t);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
