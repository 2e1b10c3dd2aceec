#pragma once
// The allocation counter of the per-frame tests: replaces the global operator new / delete and
// interposes malloc, calloc, realloc and the aligned allocators (Eigen allocates with std::malloc,
// not operator new), counting every call of the process while g_counting is set. Include it in
// exactly one file of a test executable (the definitions are the process's allocator). Under
// AddressSanitizer, which owns the allocator, there is no counting (MIMIC_COUNT_ALLOCATIONS 0) and
// the tests skip. Each test that uses it checks first that the counter sees Eigen and operator new.

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <new>

#include <malloc.h>

#if defined(__SANITIZE_ADDRESS__)
#define MIMIC_COUNT_ALLOCATIONS 0
#else
#define MIMIC_COUNT_ALLOCATIONS 1
#endif

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_new_calls{0};
std::atomic<long> g_malloc_calls{0};
}  // namespace

#if MIMIC_COUNT_ALLOCATIONS
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);

void* malloc(size_t n) {
  if (g_counting) ++g_malloc_calls;
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  if (g_counting) ++g_malloc_calls;
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  if (g_counting) ++g_malloc_calls;
  return __libc_realloc(p, n);
}
void* memalign(size_t alignment, size_t n) {
  if (g_counting) ++g_malloc_calls;
  return __libc_memalign(alignment, n);
}
void* aligned_alloc(size_t alignment, size_t n) {
  if (g_counting) ++g_malloc_calls;
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, size_t alignment, size_t n) {
  if (g_counting) ++g_malloc_calls;
  *out = __libc_memalign(alignment, n);
  return *out ? 0 : ENOMEM;
}
}

// operator new goes straight to the C allocator, so that it is counted once
namespace {
void* CountedNew(std::size_t n) {
  if (g_counting) ++g_new_calls;
  if (void* p = __libc_malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* CountedNewAligned(std::size_t n, std::align_val_t a) {
  if (g_counting) ++g_new_calls;
  if (void* p = __libc_memalign(static_cast<size_t>(a), n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
}  // namespace
void* operator new(std::size_t n) { return CountedNew(n); }
void* operator new[](std::size_t n) { return CountedNew(n); }
void* operator new(std::size_t n, std::align_val_t a) { return CountedNewAligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return CountedNewAligned(n, a); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }
#endif

namespace mimic::testing {

/// The counter as a scope: counts the allocations (operator new and the malloc family together) from
/// its construction until Stop().
class AllocationCount {
 public:
  AllocationCount() {
    g_new_calls = 0;
    g_malloc_calls = 0;
    g_counting = true;
  }
  ~AllocationCount() { g_counting = false; }
  /// Stops counting; the allocations seen.
  long Stop() {
    g_counting = false;
    return g_new_calls.load() + g_malloc_calls.load();
  }
};

}  // namespace mimic::testing
