// The library's large buffers (core/buffer.h): blocks of 32 MiB or more
// are their own mappings, 2 MiB aligned and advised for huge pages, and
// unmapped when released; smaller ones come from operator new; the
// process's operator new is glibc's own.
#include <gtest/gtest.h>

#include <complex>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <new>
#include <sstream>
#include <string>
#include <vector>

#include "core/buffer.h"
#include "core/image.h"
#include "sh/sh_transform.h"

using fogmap::LargeVector;
using fogmap::PixelBuffer;

namespace {

constexpr uintptr_t kHugePage = uintptr_t{2} << 20;

// The /proc/self/smaps entry of the mapping holding `address`: its range line
// and its VmFlags, or empty strings when no mapping holds it.
struct Mapping {
    std::string range, flags;
};
Mapping mapping_of(uintptr_t a) {
    std::ifstream smaps("/proc/self/smaps");
    std::string line;
    Mapping found;
    bool inside = false;
    while (std::getline(smaps, line)) {
        uintptr_t lo = 0, hi = 0;
        char dash = 0;
        std::istringstream head(line);
        if (head >> std::hex >> lo >> dash >> hi && dash == '-') {
            inside = a >= lo && a < hi;
            if (inside) found.range = line;
        } else if (inside && line.rfind("VmFlags:", 0) == 0) {
            found.flags = line;
        }
    }
    return found;
}

uintptr_t address(const void* p) { return reinterpret_cast<uintptr_t>(p); }

bool huge_pages_in_kernel() { return std::filesystem::exists("/sys/kernel/mm/transparent_hugepage/enabled"); }

}  // namespace

TEST(LargePages, LargeBufferIsItsOwnAlignedAdvisedMapping) {
    const size_t count = size_t{16} << 20;  // 64 MiB of floats
    auto* buffer = new PixelBuffer(count, 0.5f);
    float* data = buffer->data();
    EXPECT_EQ(address(data) % kHugePage, 0u);
    std::memset(data, 0, count * sizeof(float));  // every byte is ours to write
    data[count - 1] = 1.0f;
    const uintptr_t middle = address(data + count / 2);
    const Mapping m = mapping_of(middle);
    ASSERT_FALSE(m.range.empty());
    // "hg": MADV_HUGEPAGE was accepted for this mapping.
    if (huge_pages_in_kernel()) {
        EXPECT_NE(m.flags.find(" hg"), std::string::npos) << m.range << "\n" << m.flags;
    }
    delete buffer;
    EXPECT_TRUE(mapping_of(middle).range.empty()) << "the buffer's mapping outlived it";
}

TEST(LargePages, GrowingCopyingAndReleasingUnmapEveryBlock) {
    // A vector that grows through the threshold, copies and moves of it,
    // and the SH coefficients' buffer: each block released is gone.
    for (int round = 0; round < 3; ++round) {
        PixelBuffer grown;
        std::vector<uintptr_t> probes;
        for (size_t n = 1; n <= (size_t{24} << 20); n *= 2) {
            grown.resize(n, 1.0f);
            if (n * sizeof(float) >= fogmap::kLargeBlockBytes) probes.push_back(address(grown.data() + n / 2));
        }
        PixelBuffer copy = grown;
        EXPECT_EQ(copy.back(), 1.0f);
        PixelBuffer moved = std::move(copy);
        const uintptr_t last = address(moved.data() + moved.size() / 2);
        moved = PixelBuffer{};
        EXPECT_TRUE(mapping_of(last).range.empty());
        grown = PixelBuffer{};
        for (uintptr_t p : probes) EXPECT_TRUE(mapping_of(p).range.empty());

        fogmap::ShCoefficients sh;
        sh.alm.assign(size_t{4} << 20, {1.0, 2.0});  // 64 MiB
        EXPECT_EQ(address(sh.alm.data()) % kHugePage, 0u);
        const uintptr_t inside = address(sh.alm.data() + sh.alm.size() / 2);
        sh.alm = LargeVector<std::complex<double>>{};  // a move: the block is released (assigning {} would keep it)
        EXPECT_TRUE(mapping_of(inside).range.empty());
    }
}

TEST(LargePages, SmallBuffersComeFromTheHeap) {
    // Below the threshold: operator new's blocks (16-byte aligned, inside
    // the heap or glibc's own mappings), which glibc reuses.
    for (size_t count : std::vector<size_t>{1, 7, 100, 4096, (fogmap::kLargeBlockBytes / sizeof(float)) - 1}) {
        PixelBuffer v(count, 3.0f);
        EXPECT_EQ(address(v.data()) % 16, 0u) << count;
        EXPECT_EQ(v.back(), 3.0f);
    }
    // The process's own operator new is not replaced: a 64 MiB block from it
    // is glibc's (a chunk header before it, so never 2 MiB aligned).
    void* p = ::operator new(size_t{64} << 20);
    EXPECT_NE(address(p) % kHugePage, 0u);
    ::operator delete(p);
}

TEST(LargePages, RefusedRequestThrowsBadAlloc) {
    // More than any address space: the allocator must throw, not return null.
    volatile size_t huge = ~size_t{0} / sizeof(float) - (size_t{64} << 20);  // volatile: not a constant the compiler warns about
    const size_t absurd = huge;
    fogmap::LargePageAllocator<float> allocator;
    EXPECT_THROW(static_cast<void>(allocator.allocate(absurd)), std::bad_alloc);
    EXPECT_THROW(static_cast<void>(allocator.allocate(~size_t{0})), std::bad_alloc);
}
