// Large blocks on transparent huge pages (docs/design.md section 14).
//
// The executables' replacement of the global operator new and delete (the
// replaceable allocation functions of the C++ standard; it also serves the
// C++ allocations of OpenImageIO and OpenEXR). A block of 4 MiB or more is
// mapped on its own, aligned to 2 MiB and advised MADV_HUGEPAGE, so that its
// first touch costs one fault per 2 MiB instead of one per 4 KiB page. Linux
// here leaves huge pages to madvise ("[madvise]" in
// /sys/kernel/mm/transparent_hugepage/enabled), and a 400 MB image of an
// 8192x4096 map took 100,000 faults. Smaller blocks come from malloc.
//
// Every block carries a 16-byte header before it (which keeps malloc's
// 16-byte alignment): the bytes mapped, 0 for a malloc'd block, and the
// offset from the mapping's start. The aligned forms (std::align_val_t) are
// not replaced: the library's own pair them with free().
#include <sys/mman.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>

namespace {

struct Header {
    size_t mapped;  // bytes mapped for the block, or 0 when it came from malloc
    size_t offset;  // from the start of the mapping (or of the malloc'd block) to the data
};
static_assert(sizeof(Header) == 16, "the header keeps 16-byte alignment");

constexpr size_t kLargeBlock = size_t{4} << 20;
constexpr size_t kHugePage = size_t{2} << 20;

void* allocate(size_t size) noexcept {
    if (size > SIZE_MAX - sizeof(Header) - kHugePage) return nullptr;  // the sums below would wrap
    if (size >= kLargeBlock) {
        const size_t mapped = size + sizeof(Header) + kHugePage;  // room to align the data to 2 MiB
        void* base = mmap(nullptr, mapped, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
        if (base != MAP_FAILED) {
            const uintptr_t start = reinterpret_cast<uintptr_t>(base);
            const uintptr_t data = (start + sizeof(Header) + kHugePage - 1) & ~(kHugePage - 1);
            // Advice only: a kernel without huge pages refuses it, harmlessly.
            const size_t advised = std::min((size + kHugePage - 1) & ~(kHugePage - 1), start + mapped - data);
            madvise(reinterpret_cast<void*>(data), advised, MADV_HUGEPAGE);
            auto* header = reinterpret_cast<Header*>(data - sizeof(Header));
            header->mapped = mapped;
            header->offset = data - start;
            return reinterpret_cast<void*>(data);
        }
        // Out of address space for a mapping: malloc may still find room.
    }
    void* block = std::malloc(size + sizeof(Header));
    if (!block) return nullptr;
    auto* header = static_cast<Header*>(block);
    header->mapped = 0;
    header->offset = sizeof(Header);
    return header + 1;
}

void release(void* data) noexcept {
    if (!data) return;
    const Header* header = static_cast<const Header*>(data) - 1;
    char* start = static_cast<char*>(data) - header->offset;
    if (header->mapped) munmap(start, header->mapped);
    else std::free(start);
}

void* allocate_or_throw(size_t size) {
    for (;;) {
        if (void* p = allocate(size)) return p;
        std::new_handler handler = std::get_new_handler();
        if (!handler) throw std::bad_alloc();
        handler();
    }
}

}  // namespace

void* operator new(size_t size) { return allocate_or_throw(size); }
void* operator new[](size_t size) { return allocate_or_throw(size); }
void* operator new(size_t size, const std::nothrow_t&) noexcept {
    try {
        return allocate_or_throw(size);
    } catch (...) {
        return nullptr;
    }
}
void* operator new[](size_t size, const std::nothrow_t&) noexcept {
    try {
        return allocate_or_throw(size);
    } catch (...) {
        return nullptr;
    }
}
void operator delete(void* p) noexcept { release(p); }
void operator delete[](void* p) noexcept { release(p); }
void operator delete(void* p, size_t) noexcept { release(p); }
void operator delete[](void* p, size_t) noexcept { release(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { release(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { release(p); }
