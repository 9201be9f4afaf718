// Large buffers on transparent huge pages (docs/design.md section 14).
//
// Image pixels and SH coefficients live in LargeVector: a block of 32 MiB
// or more is mapped on its own, aligned to 2 MiB and advised MADV_HUGEPAGE,
// so that its first touch costs one fault per 2 MiB instead of one per
// 4 KiB page (Linux here leaves huge pages to madvise, and the 400 MB image
// of an 8192x4096 map took 100,000 faults). Smaller blocks come from
// operator new: glibc maps blocks above its own threshold (at most 32 MiB)
// anyway, and below it reuses freed memory, which no fresh mapping beats.
// Under AddressSanitizer every block comes from operator new, so that it
// sees them.
#pragma once
#include <complex>
#include <cstddef>
#include <limits>
#include <new>
#include <vector>

namespace fogmap {

// Blocks of at least this many bytes are their own huge-page mappings.
constexpr std::size_t kLargeBlockBytes = std::size_t{32} << 20;

void* allocate_large(std::size_t bytes);                 // throws std::bad_alloc
void release_large(void* data, std::size_t bytes) noexcept;  // `bytes` as allocated

template <class T>
struct LargePageAllocator {
    using value_type = T;
    LargePageAllocator() noexcept = default;
    template <class U>
    LargePageAllocator(const LargePageAllocator<U>&) noexcept {}
    T* allocate(std::size_t n) {
        if (n > std::numeric_limits<std::size_t>::max() / sizeof(T)) throw std::bad_array_new_length();
        return static_cast<T*>(allocate_large(n * sizeof(T)));
    }
    void deallocate(T* p, std::size_t n) noexcept { release_large(p, n * sizeof(T)); }
    template <class U>
    bool operator==(const LargePageAllocator<U>&) const noexcept {
        return true;
    }
};

template <class T>
using LargeVector = std::vector<T, LargePageAllocator<T>>;
using PixelBuffer = LargeVector<float>;

}  // namespace fogmap
