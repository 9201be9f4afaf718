// The executables' operator new and delete (cli/large_pages.cpp): large
// blocks are their own mappings, 2 MiB aligned and advised for huge pages;
// small ones come from malloc; every form releases what it took.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <new>
#include <sstream>
#include <string>
#include <vector>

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

TEST(LargePages, LargeBlockIsItsOwnAlignedAdvisedMapping) {
    const size_t bytes = size_t{64} << 20;
    auto* block = static_cast<unsigned char*>(::operator new(bytes));
    EXPECT_EQ(reinterpret_cast<uintptr_t>(block) % kHugePage, 0u);
    std::memset(block, 0xab, bytes);  // every byte is ours to write
    EXPECT_EQ(block[0], 0xab);
    EXPECT_EQ(block[bytes - 1], 0xab);
    const uintptr_t middle = address(block + bytes / 2);
    const Mapping m = mapping_of(middle);
    ASSERT_FALSE(m.range.empty());
    // "hg": MADV_HUGEPAGE was accepted for this mapping.
    if (huge_pages_in_kernel()) {
        EXPECT_NE(m.flags.find(" hg"), std::string::npos) << m.range << "\n" << m.flags;
    }
    ::operator delete(block);
    EXPECT_TRUE(mapping_of(middle).range.empty()) << "the block's mapping outlived its delete";
}

TEST(LargePages, ArraySizedAndNothrowFormsRelease) {
    const size_t count = size_t{8} << 20;  // 32 MiB of floats
    for (int round = 0; round < 3; ++round) {
        float* a = new float[count];
        a[count - 1] = 1.0f;
        const uintptr_t probe = address(a + count / 2);
        delete[] a;
        EXPECT_TRUE(mapping_of(probe).range.empty());

        std::unique_ptr<std::vector<double>> v = std::make_unique<std::vector<double>>(count, 2.0);  // sized delete underneath
        EXPECT_EQ((*v)[count - 1], 2.0);
        const uintptr_t inside = address(v->data() + count / 2);
        v.reset();
        EXPECT_TRUE(mapping_of(inside).range.empty());

        void* n = ::operator new(size_t{16} << 20, std::nothrow);
        ASSERT_NE(n, nullptr);
        ::operator delete(n, std::nothrow);
    }
}

TEST(LargePages, SmallBlocksKeepSixteenByteAlignment) {
    std::vector<void*> blocks;
    for (size_t size : std::vector<size_t>{1, 7, 16, 24, 100, 4096, 65536, (size_t{4} << 20) - 1}) {
        void* p = ::operator new(size);
        EXPECT_EQ(reinterpret_cast<uintptr_t>(p) % 16, 0u) << size;
        std::memset(p, 0x5a, size);
        blocks.push_back(p);
    }
    for (void* p : blocks) ::operator delete(p);
    int* one = new int(42);
    EXPECT_EQ(*one, 42);
    delete one;
}

TEST(LargePages, RefusedRequestThrowsBadAlloc) {
    // More than any address space: mmap and malloc both refuse, so operator
    // new must throw (no new_handler is installed) and nothrow must give null.
    volatile size_t huge = ~size_t{0} - (size_t{64} << 20);  // volatile: not a constant the compiler warns about
    const size_t absurd = huge;
    EXPECT_THROW(static_cast<void>(::operator new(absurd)), std::bad_alloc);
    EXPECT_EQ(::operator new(absurd, std::nothrow), nullptr);
}
