#pragma once
/// Counts every heap allocation of the process, for the tests that check that a per-frame path
/// allocates nothing (STYLE habit 4). Include it in exactly one file of a test executable: it
/// replaces the global operator new / delete and interposes malloc, calloc, realloc and the aligned
/// allocators (Eigen allocates with std::malloc, not operator new). Under AddressSanitizer, which
/// owns the allocator, nothing is counted: MIMIC_COUNT_ALLOCATIONS is 0 and the tests should skip.
///
///   mimic::testing::AllocationCount count;   // counting starts
///   ... the path under test ...
///   EXPECT_EQ(count.Stop(), 0);               // counting stops: allocations seen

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

namespace mimic::testing::allocation_detail {
inline std::atomic<bool> counting{false};
inline std::atomic<long> calls{0};
}  // namespace mimic::testing::allocation_detail

#if MIMIC_COUNT_ALLOCATIONS
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);

#define MIMIC_COUNT_ONE() \
  if (mimic::testing::allocation_detail::counting) ++mimic::testing::allocation_detail::calls
void* malloc(size_t n) {
  MIMIC_COUNT_ONE();
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  MIMIC_COUNT_ONE();
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  MIMIC_COUNT_ONE();
  return __libc_realloc(p, n);
}
void* memalign(size_t alignment, size_t n) {
  MIMIC_COUNT_ONE();
  return __libc_memalign(alignment, n);
}
void* aligned_alloc(size_t alignment, size_t n) {
  MIMIC_COUNT_ONE();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, size_t alignment, size_t n) {
  MIMIC_COUNT_ONE();
  *out = __libc_memalign(alignment, n);
  return *out ? 0 : ENOMEM;
}
}

// operator new goes straight to the C allocator, so that it is counted once
namespace mimic::testing::allocation_detail {
inline void* CountedNew(std::size_t n) {
  MIMIC_COUNT_ONE();
  if (void* p = __libc_malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
inline void* CountedNewAligned(std::size_t n, std::align_val_t a) {
  MIMIC_COUNT_ONE();
  if (void* p = __libc_memalign(static_cast<size_t>(a), n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
}  // namespace mimic::testing::allocation_detail
#undef MIMIC_COUNT_ONE
void* operator new(std::size_t n) { return mimic::testing::allocation_detail::CountedNew(n); }
void* operator new[](std::size_t n) { return mimic::testing::allocation_detail::CountedNew(n); }
void* operator new(std::size_t n, std::align_val_t a) { return mimic::testing::allocation_detail::CountedNewAligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) {
  return mimic::testing::allocation_detail::CountedNewAligned(n, a);
}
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

/// Counts the allocations from its construction until Stop().
class AllocationCount {
 public:
  AllocationCount() {
    allocation_detail::calls = 0;
    allocation_detail::counting = true;
  }
  ~AllocationCount() { allocation_detail::counting = false; }
  /// Stops counting; the allocations seen.
  long Stop() {
    allocation_detail::counting = false;
    return allocation_detail::calls.load();
  }
};

}  // namespace mimic::testing
