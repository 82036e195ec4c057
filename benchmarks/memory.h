#pragma once
// Heap bytes counted per benchmark case.
//
// Peak resident set size (VmHWM in /proc/self/status) cannot be reset
// between the cases of one benchmark process, so the benchmarks count heap
// bytes instead: this header replaces malloc, calloc, realloc, free and the
// aligned allocators of glibc with thin wrappers around glibc's own
// (__libc_malloc, ...). Eigen, operator new, CHOLMOD, Ipopt and MUMPS
// (gfortran ALLOCATE) all end there, so the counter sees every heap block
// of the solvers. What it does not see: OpenBLAS's work buffers (mmap, a
// fixed size independent of the problem) and thread stacks.
//
//   const ilc::bench::HeapScope scope;   // baseline = bytes live now
//   ... work ...
//   scope.peak_bytes();       // largest live bytes above the baseline since the scope began
//   scope.retained_bytes();   // live bytes above the baseline now
//   scope.allocations();      // blocks allocated since the scope began
//
// Sizes are malloc_usable_size() of each block (the allocator's real size,
// a few bytes above the request). Scopes do not nest: a new scope resets the
// peak. Include this header in exactly one translation unit of an
// executable (it defines the C allocation functions). Under AddressSanitizer,
// which owns malloc, nothing is counted and HeapCounting() is false.

#include <atomic>
#include <cstddef>
#include <cstdint>

#if defined(__SANITIZE_ADDRESS__)
#define ILC_BENCH_COUNT_HEAP 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ILC_BENCH_COUNT_HEAP 0
#endif
#endif
#if !defined(ILC_BENCH_COUNT_HEAP) && defined(__GLIBC__)
#define ILC_BENCH_COUNT_HEAP 1
#endif
#ifndef ILC_BENCH_COUNT_HEAP
#define ILC_BENCH_COUNT_HEAP 0
#endif

#if ILC_BENCH_COUNT_HEAP
#include <malloc.h>
#endif

namespace ilc::bench {
namespace heap_internal {
// Constant-initialised, so valid before any constructor runs (the dynamic
// loader and libstdc++ allocate early).
inline std::atomic<std::int64_t> live{0};
inline std::atomic<std::int64_t> peak{0};
inline std::atomic<std::int64_t> count{0};

inline void Added(void* block) {
#if ILC_BENCH_COUNT_HEAP
  if (block == nullptr) return;
  const auto size = static_cast<std::int64_t>(malloc_usable_size(block));
  const std::int64_t now = live.fetch_add(size, std::memory_order_relaxed) + size;
  count.fetch_add(1, std::memory_order_relaxed);
  std::int64_t seen = peak.load(std::memory_order_relaxed);
  while (now > seen && !peak.compare_exchange_weak(seen, now, std::memory_order_relaxed)) {
  }
#else
  (void)block;
#endif
}

inline void Removed(void* block) {
#if ILC_BENCH_COUNT_HEAP
  if (block == nullptr) return;
  live.fetch_sub(static_cast<std::int64_t>(malloc_usable_size(block)), std::memory_order_relaxed);
#else
  (void)block;
#endif
}
}  // namespace heap_internal

/// True if this build counts heap bytes (glibc, no AddressSanitizer).
constexpr bool HeapCounting() { return ILC_BENCH_COUNT_HEAP != 0; }

/// Heap use from construction on; see the file comment.
class HeapScope {
 public:
  HeapScope()
      : base_live_(heap_internal::live.load(std::memory_order_relaxed)),
        base_count_(heap_internal::count.load(std::memory_order_relaxed)) {
    heap_internal::peak.store(base_live_, std::memory_order_relaxed);
  }
  /// Largest live bytes above the baseline since construction.
  double peak_bytes() const {
    return static_cast<double>(heap_internal::peak.load(std::memory_order_relaxed) - base_live_);
  }
  /// Live bytes above the baseline now (negative if the scope freed older blocks).
  double retained_bytes() const {
    return static_cast<double>(heap_internal::live.load(std::memory_order_relaxed) - base_live_);
  }
  /// Heap blocks allocated since construction.
  double allocations() const {
    return static_cast<double>(heap_internal::count.load(std::memory_order_relaxed) - base_count_);
  }

 private:
  std::int64_t base_live_;
  std::int64_t base_count_;
};

}  // namespace ilc::bench

#if ILC_BENCH_COUNT_HEAP
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* block, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* block);

void* malloc(std::size_t size) noexcept {
  void* block = __libc_malloc(size);
  ilc::bench::heap_internal::Added(block);
  return block;
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  void* block = __libc_calloc(count, size);
  ilc::bench::heap_internal::Added(block);
  return block;
}
void* realloc(void* block, std::size_t size) noexcept {
  ilc::bench::heap_internal::Removed(block);
  void* moved = __libc_realloc(block, size);
  // realloc(p, 0) frees p and may return null; a failed realloc keeps p.
  if (moved != nullptr) {
    ilc::bench::heap_internal::Added(moved);
  } else if (size != 0) {
    ilc::bench::heap_internal::Added(block);
  }
  return moved;
}
void free(void* block) noexcept {
  ilc::bench::heap_internal::Removed(block);
  __libc_free(block);
}
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  void* block = __libc_memalign(alignment, size);
  ilc::bench::heap_internal::Added(block);
  return block;
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  return memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  void* block = __libc_memalign(alignment, size);
  if (block == nullptr) return 12;  // ENOMEM
  ilc::bench::heap_internal::Added(block);
  *out = block;
  return 0;
}
}
#endif
