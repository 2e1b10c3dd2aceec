#pragma once
// The allocation counter of the tests that check "allocates nothing" on a per-frame or per-tick
// path. Include it in exactly one source file of a test executable (it defines the allocator
// functions of the process) and bracket the path with StartCounting() / StopCounting().
//
// It replaces the global operator new / delete and also interposes malloc, calloc, realloc and the
// aligned allocators: Eigen (and C code such as MuJoCo) allocate with std::malloc, not operator
// new. operator new goes straight to the C allocator, so that an allocation is counted once. Under
// AddressSanitizer, which owns the allocator, there is no counting: kCountingAllocations is false
// and the tests skip. The self-check below (a test in every executable that includes this) makes
// sure the counter sees both kinds, so that a zero can be trusted.

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

#include <malloc.h>

#include <Eigen/Core>
#include <gtest/gtest.h>

#if defined(__SANITIZE_ADDRESS__)
#define MIMIC_COUNT_ALLOCATIONS 0
#else
#define MIMIC_COUNT_ALLOCATIONS 1
#endif

namespace mimic::alloc_counter {

inline constexpr bool kCountingAllocations = MIMIC_COUNT_ALLOCATIONS;

/// Allocations counted between StartCounting and StopCounting.
struct Count {
  long news = 0;     ///< operator new / new[] (any alignment)
  long mallocs = 0;  ///< malloc, calloc, realloc, memalign, aligned_alloc, posix_memalign
  long total() const { return news + mallocs; }
};

inline std::atomic<bool> g_counting{false};
inline std::atomic<long> g_new_calls{0};
inline std::atomic<long> g_malloc_calls{0};

/// Zeroes the counts and starts counting (every thread of the process).
inline void StartCounting() {
  g_new_calls = 0;
  g_malloc_calls = 0;
  g_counting = true;
}
/// Stops counting and returns the counts since StartCounting.
inline Count StopCounting() {
  g_counting = false;
  return {g_new_calls.load(), g_malloc_calls.load()};
}

}  // namespace mimic::alloc_counter

#if MIMIC_COUNT_ALLOCATIONS
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);

void* malloc(size_t n) {
  if (mimic::alloc_counter::g_counting) ++mimic::alloc_counter::g_malloc_calls;
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  if (mimic::alloc_counter::g_counting) ++mimic::alloc_counter::g_malloc_calls;
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  if (mimic::alloc_counter::g_counting) ++mimic::alloc_counter::g_malloc_calls;
  return __libc_realloc(p, n);
}
void* memalign(size_t alignment, size_t n) {
  if (mimic::alloc_counter::g_counting) ++mimic::alloc_counter::g_malloc_calls;
  return __libc_memalign(alignment, n);
}
void* aligned_alloc(size_t alignment, size_t n) {
  if (mimic::alloc_counter::g_counting) ++mimic::alloc_counter::g_malloc_calls;
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, size_t alignment, size_t n) {
  if (mimic::alloc_counter::g_counting) ++mimic::alloc_counter::g_malloc_calls;
  *out = __libc_memalign(alignment, n);
  return *out ? 0 : ENOMEM;
}
}

namespace mimic::alloc_counter {
inline void* CountedNew(std::size_t n) {
  if (g_counting) ++g_new_calls;
  if (void* p = __libc_malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
inline void* CountedNewAligned(std::size_t n, std::align_val_t a) {
  if (g_counting) ++g_new_calls;
  if (void* p = __libc_memalign(static_cast<size_t>(a), n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
}  // namespace mimic::alloc_counter
void* operator new(std::size_t n) { return mimic::alloc_counter::CountedNew(n); }
void* operator new[](std::size_t n) { return mimic::alloc_counter::CountedNew(n); }
void* operator new(std::size_t n, std::align_val_t a) { return mimic::alloc_counter::CountedNewAligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return mimic::alloc_counter::CountedNewAligned(n, a); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }
#endif

// The self-check: a counter that cannot fail proves nothing. It must see Eigen's heap (std::malloc)
// and operator new alike.
TEST(AllocationCounter, SeesEigenAndOperatorNew) {
  if (!mimic::alloc_counter::kCountingAllocations) GTEST_SKIP() << "allocations are not counted under AddressSanitizer";
  mimic::alloc_counter::StartCounting();
  Eigen::VectorXd v = Eigen::VectorXd::Random(1000);
  int* volatile p = new int(3);
  const mimic::alloc_counter::Count c = mimic::alloc_counter::StopCounting();
  volatile double sink = v.sum() + *p;
  (void)sink;
  delete p;
  EXPECT_GE(c.mallocs, 1);
  EXPECT_GE(c.news, 1);
}
