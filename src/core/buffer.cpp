#include "core/buffer.h"

#include <sys/mman.h>

#include <cstdint>

namespace fogmap {
namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kMapLargeBlocks = false;  // AddressSanitizer sees operator new's blocks only
#else
constexpr bool kMapLargeBlocks = true;
#endif
constexpr std::uintptr_t kHugePage = std::uintptr_t{2} << 20;
constexpr std::size_t kPage = 4096;

std::size_t round_up(std::size_t bytes, std::size_t to) { return (bytes + to - 1) & ~(to - 1); }

}  // namespace

void* allocate_large(std::size_t bytes) {
    if (!kMapLargeBlocks || bytes < kLargeBlockBytes) return ::operator new(bytes);
    if (bytes > SIZE_MAX - 2 * kHugePage) throw std::bad_alloc();
    // Map 2 MiB more than needed, keep the 2 MiB-aligned part and give back the rest.
    const std::size_t length = round_up(bytes, kPage);
    const std::size_t mapped = length + kHugePage;
    void* base = mmap(nullptr, mapped, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (base == MAP_FAILED) throw std::bad_alloc();
    const std::uintptr_t start = reinterpret_cast<std::uintptr_t>(base);
    const std::uintptr_t data = (start + kHugePage - 1) & ~(kHugePage - 1);
    if (data > start) munmap(base, data - start);
    if (start + mapped > data + length) munmap(reinterpret_cast<void*>(data + length), start + mapped - (data + length));
    // Advice only: a kernel without transparent huge pages refuses it, harmlessly.
    madvise(reinterpret_cast<void*>(data), length, MADV_HUGEPAGE);
    return reinterpret_cast<void*>(data);
}

void release_large(void* data, std::size_t bytes) noexcept {
    if (!data) return;
    if (kMapLargeBlocks && bytes >= kLargeBlockBytes) {
        munmap(data, round_up(bytes, kPage));
        return;
    }
    ::operator delete(data);
}

}  // namespace fogmap
