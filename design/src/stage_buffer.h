#pragma once
// Private to ilc::design: a large array of doubles in memory that is cheap
// to touch first (the lifted LTV model, the packed Riccati stages).

#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <memory>
#include <new>
#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace ilc::design::internal {

/// A large array of doubles written once and streamed by every sweep (the
/// closed-loop stage matrices of LqRiccati::Pack, the LTV model of a
/// LiftedSystem). Fresh memory
/// is expensive to touch first: on the test machine (a virtual machine)
/// 42 MB (N = 1e4, n = 20) took about 150 ms in 4 kB pages and about 6 ms
/// in 2 MB pages. So above 4 MB the block is 2 MB aligned and, on Linux,
/// advised for transparent huge pages (MADV_HUGEPAGE; a hint the kernel
/// may ignore, with the same results).
class StageBuffer {
 public:
  void Allocate(std::size_t count) {
    const std::size_t bytes = count * sizeof(double);
    constexpr std::size_t kHuge = std::size_t{2} << 20;
    const bool huge = bytes >= 2 * kHuge;
    const std::size_t align = huge ? kHuge : 64;
    const std::size_t size = std::max<std::size_t>(align, (bytes + align - 1) / align * align);
    data_.reset(static_cast<double*>(std::aligned_alloc(align, size)));
    if (!data_) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (huge) madvise(data_.get(), size, MADV_HUGEPAGE);
#endif
  }
  void Release() { data_.reset(); }
  double* data() { return data_.get(); }
  const double* data() const { return data_.get(); }

 private:
  struct Free {
    void operator()(double* p) const { std::free(p); }
  };
  std::unique_ptr<double, Free> data_;
};

}  // namespace ilc::design::internal
