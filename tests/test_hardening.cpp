// Faults a run must survive without leaving a broken or mixed output set:
// interruption, a full disk, a second run into the same folder, the
// leftovers of a killed run. Each runs the real executable as a child.
#include <gtest/gtest.h>
#include <sys/file.h>

#include <cmath>
#include <filesystem>

#include "image_files.h"
#include "scratch.h"
#include "spawn.h"

namespace fs = std::filesystem;
using namespace fogmap;

namespace {

const std::string kFogmap = FOGMAP_EXE;

// Every entry of a folder, hidden ones included.
std::vector<std::string> entries(const fs::path& dir) {
    std::vector<std::string> names;
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) names.push_back(it->path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

std::string sky(const fs::path& dir, int w) {
    return test::write_latlong(dir, "sky.exr", w, w / 2, [](const double* d) { return 1.0 + 0.5 * d[1] + (d[2] > 0.995 ? 5000.0 : 0.0); });
}

// SIGTERM and SIGINT in the middle of a run: exit 143 / 130, and the output
// folder holds nothing (no temp file, no partial folder, no lock file).
TEST(Hardening, InterruptedRunLeavesNothing) {
    const fs::path dir = test::scratch_dir("interrupt");
    const std::string input = sky(dir, 512);
    for (const auto& [sig, code] : {std::pair{SIGTERM, 143}, std::pair{SIGINT, 130}}) {
        const fs::path out = dir / ("out" + std::to_string(sig));
        const test::Outcome r = test::spawn(kFogmap, {"convolve", input, "-o", out.string(), "--tsv", "0.5", "-q"}, {-1, sig, 700});
        EXPECT_EQ(r.exit_code, code) << r.stderr_text;
        EXPECT_NE(r.stderr_text.find("interrupted"), std::string::npos) << r.stderr_text;
        EXPECT_EQ(entries(out), std::vector<std::string>{}) << "signal " << sig;
    }
}

// A "full disk" (writes fail past 64 KB) part-way through: exit 5 naming the
// file, and neither a partial file nor a partial set under the final names.
TEST(Hardening, FullDiskLeavesNoPartialSet) {
    const fs::path dir = test::scratch_dir("full");
    const std::string input = sky(dir, 256);
    const fs::path out = dir / "out";
    const test::Outcome r = test::spawn(kFogmap, {"convolve", input, "-o", out.string(), "--tsv", "0.5", "-q", "--compression", "none"}, {64 * 1024});
    EXPECT_EQ(r.exit_code, 5) << r.stderr_text;
    EXPECT_NE(r.stderr_text.find(".exr"), std::string::npos) << r.stderr_text;
    EXPECT_EQ(entries(out), std::vector<std::string>{});
}

// A second run into a folder another run holds refuses (exit 5) and says so.
TEST(Hardening, ConcurrentRunIntoOneFolderRefuses) {
    const fs::path dir = test::scratch_dir("lock");
    const std::string input = sky(dir, 64);
    const fs::path out = dir / "out";
    fs::create_directories(out);
    const int fd = open((out / ".fogmap.lock").c_str(), O_RDWR | O_CREAT, 0644);
    ASSERT_EQ(flock(fd, LOCK_EX | LOCK_NB), 0);
    const test::Outcome held = test::spawn(kFogmap, {"convolve", input, "-o", out.string(), "--tsv", "0.5", "-q"});
    EXPECT_EQ(held.exit_code, 5);
    EXPECT_NE(held.stderr_text.find("another fogmap run"), std::string::npos) << held.stderr_text;
    EXPECT_FALSE(fs::exists(out / "fogged.exr"));
    close(fd);
    fs::remove(out / ".fogmap.lock");
    const test::Outcome free = test::spawn(kFogmap, {"convolve", input, "-o", out.string(), "--tsv", "0.5", "-q", "--outputs", "fogged"});
    EXPECT_EQ(free.exit_code, 0) << free.stderr_text;
    EXPECT_EQ(entries(out), std::vector<std::string>{"fogged.exr"});  // and its lock is gone
}

// The partial folder of a killed run (its pid no longer exists) is removed
// by the next run into the folder; a live process's is left alone.
TEST(Hardening, NextRunRemovesAKilledRunsLeftovers) {
    const fs::path dir = test::scratch_dir("stale");
    const std::string input = sky(dir, 64);
    const fs::path out = dir / "out";
    const fs::path stale = out / (".fogmap-partial-" + std::to_string(test::dead_pid()));
    const fs::path live = out / (".fogmap-partial-" + std::to_string(getppid()));
    fs::create_directories(stale);
    fs::create_directories(live);
    std::ofstream(stale / ".fogged.tmp-1.exr") << "half a file";
    const test::Outcome r = test::spawn(kFogmap, {"convolve", input, "-o", out.string(), "--tsv", "0.5", "-q", "--outputs", "fogged"});
    EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
    EXPECT_FALSE(fs::exists(stale));
    EXPECT_TRUE(fs::exists(live));
}

}  // namespace
