// Faults a run must survive without leaving a broken or mixed output set:
// interruption, a full disk, a second run into the same folder, the
// leftovers of a killed run. Each runs the real executable as a child.
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfRgba.h>
#include <OpenEXR/ImfTileDescriptionAttribute.h>
#include <OpenEXR/ImfTiledRgbaFile.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/file.h>
#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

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
    const std::string input = sky(dir, 1024);  // a run of several seconds
    for (const auto& [sig, code] : {std::pair{SIGTERM, 143}, std::pair{SIGINT, 130}}) {
        const fs::path out = dir / ("out" + std::to_string(sig));
        // The signal comes once the run is writing (its partial folder exists), however loaded the machine.
        auto writing = [&] {
            std::error_code ec;
            for (fs::directory_iterator it(out, ec), end; !ec && it != end; it.increment(ec))
                if (it->path().filename().string().rfind(".fogmap-partial-", 0) == 0) return true;
            return false;
        };
        const test::Outcome r = test::spawn(kFogmap, {"convolve", input, "-o", out.string(), "--tsv", "0.5", "-q"}, {-1, sig, 200, writing});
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
    const test::Outcome r = test::spawn(kFogmap, {"convolve", input, "-o", out.string(), "--tsv", "0.5", "-q", "--outputs", "fogged,sh,report"});
    EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
    EXPECT_FALSE(fs::exists(stale));
    EXPECT_TRUE(fs::exists(live));
    // report.json names the whole set it belongs to, with each file's size.
    std::ifstream f(out / "report.json");
    const auto files = nlohmann::json::parse(f).at("files");
    ASSERT_EQ(files.size(), 2u);
    for (const auto& e : files) EXPECT_EQ(e.at("bytes").get<uintmax_t>(), fs::file_size(out / e.at("file").get<std::string>())) << e;
}

}  // namespace

namespace {

// Writes a small EXR through OIIO with the given spec and pixel values.
std::string write_exr_spec(const fs::path& path, const OIIO::ImageSpec& spec, float value = 1.0f) {
    std::vector<float> px(static_cast<size_t>(spec.width) * spec.height * spec.nchannels, value);
    auto out = OIIO::ImageOutput::create(path.string());
    EXPECT_TRUE(out && out->open(path.string(), spec) && out->write_image(OIIO::TypeDesc::FLOAT, px.data()) && out->close()) << path;
    return path.string();
}

test::Outcome convolve(const std::string& input, const fs::path& out, std::vector<std::string> extra = {}, const std::string& tsv = "0.5") {
    std::vector<std::string> args{"convolve", input, "-o", out.string(), "--tsv", tsv, "-q", "--outputs", "fogged,report"};
    args.insert(args.end(), extra.begin(), extra.end());
    return test::spawn(kFogmap, args);
}

}  // namespace

// A FIFO or a device would block or never end: refused before opening, exit 3.
TEST(Hardening, NonRegularInputIsRefusedAtOnce) {
    const fs::path dir = test::scratch_dir("fifo");
    const fs::path fifo = dir / "map.exr";
    ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
    for (const std::string& input : {fifo.string(), std::string("/dev/zero")}) {
        const auto t0 = std::chrono::steady_clock::now();
        const test::Outcome r = convolve(input, dir / "out");
        EXPECT_EQ(r.exit_code, 3) << r.stderr_text;
        EXPECT_NE(r.stderr_text.find(input + ": is not a regular file"), std::string::npos) << r.stderr_text;
        EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
    }
}

// A tiny file whose header claims 32768x16384 is refused from the header,
// before any allocation (exit 4 naming the file, its size and the limit).
TEST(Hardening, HeaderAloneDoesNotDecideMemory) {
    const fs::path dir = test::scratch_dir("huge");
    const fs::path path = dir / "huge.exr";
    {
        // A tiled file with only its first tile written: OpenEXR completes the header and offset table.
        Imf::TiledRgbaOutputFile file(path.c_str(), 32768, 16384, 256, 256, Imf::ONE_LEVEL, Imf::ROUND_DOWN, Imf::WRITE_RGB);
        std::vector<Imf::Rgba> tile(256 * 256, Imf::Rgba(1, 1, 1, 1));
        file.setFrameBuffer(tile.data(), 1, 256);
        file.writeTile(0, 0);
    }
    ASSERT_LT(fs::file_size(path), 1u << 20);
    const auto t0 = std::chrono::steady_clock::now();
    const test::Outcome r = convolve(path.string(), dir / "out");
    EXPECT_EQ(r.exit_code, 4) << r.stderr_text;
    EXPECT_NE(r.stderr_text.find(path.string() + ": is 32768x16384 (536870912 pixels), more than --max-pixels 134217728"), std::string::npos) << r.stderr_text;
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
    // --max-pixels lowers the limit.
    const std::string small = test::write_latlong(dir, "small.exr", 64, 32, [](const double*) { return 1.0; });
    const test::Outcome limited = convolve(small, dir / "out2", {"--max-pixels", "1000"});
    EXPECT_EQ(limited.exit_code, 4);
    EXPECT_NE(limited.stderr_text.find("more than --max-pixels 1000"), std::string::npos) << limited.stderr_text;
}

// Channels are taken by name: Y,A is grey (alpha ignored, with a warning);
// R,G alone, a cropped data window and a multi-part file are refused (exit 4).
TEST(Hardening, ChannelsWindowsAndPartsAreNotMisread) {
    const fs::path dir = test::scratch_dir("channels");
    {
        OIIO::ImageSpec spec(64, 32, 2, OIIO::TypeDesc::FLOAT);
        spec.channelnames = {"Y", "A"};
        spec.alpha_channel = 1;
        std::vector<float> px(64 * 32 * 2);
        for (size_t i = 0; i < px.size(); i += 2) px[i] = 2.0f, px[i + 1] = 0.25f;
        auto out = OIIO::ImageOutput::create((dir / "ya.exr").string());
        ASSERT_TRUE(out->open((dir / "ya.exr").string(), spec) && out->write_image(OIIO::TypeDesc::FLOAT, px.data()) && out->close());
        const test::Outcome r = convolve((dir / "ya.exr").string(), dir / "ya", {}, "0");
        ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
        const Image fogged = test::read_rgb((dir / "ya" / "fogged.exr").string());
        for (float v : fogged.rgb) ASSERT_EQ(v, 2.0f);  // Tsv 0: the map itself, Y in R, G and B (not A in B)
        const std::string report = [&] {
            std::ifstream f(dir / "ya" / "report.json");
            return std::string(std::istreambuf_iterator<char>(f), {});
        }();
        EXPECT_NE(report.find("alpha channel is ignored"), std::string::npos);
    }
    {
        OIIO::ImageSpec spec(64, 32, 2, OIIO::TypeDesc::FLOAT);
        spec.channelnames = {"R", "G"};
        const test::Outcome r = convolve(write_exr_spec(dir / "rg.exr", spec), dir / "rg");
        EXPECT_EQ(r.exit_code, 4) << r.stderr_text;
        EXPECT_NE(r.stderr_text.find("has channels R,G"), std::string::npos) << r.stderr_text;
    }
    {
        OIIO::ImageSpec spec(32, 32, 3, OIIO::TypeDesc::FLOAT);  // data 32x32 inside a 64x32 display window
        spec.full_width = 64, spec.full_height = 32;
        const test::Outcome r = convolve(write_exr_spec(dir / "crop.exr", spec), dir / "crop");
        EXPECT_EQ(r.exit_code, 4) << r.stderr_text;
        EXPECT_NE(r.stderr_text.find("is not its display window"), std::string::npos) << r.stderr_text;
    }
    {
        const fs::path path = dir / "parts.exr";
        OIIO::ImageSpec specs[2] = {OIIO::ImageSpec(64, 32, 3, OIIO::TypeDesc::FLOAT), OIIO::ImageSpec(64, 32, 3, OIIO::TypeDesc::FLOAT)};
        specs[0].attribute("oiio:subimagename", "sky");
        specs[1].attribute("oiio:subimagename", "ground");
        std::vector<float> px(64 * 32 * 3, 1.0f);
        auto out = OIIO::ImageOutput::create(path.string());
        ASSERT_TRUE(out->open(path.string(), 2, specs));
        ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()));
        ASSERT_TRUE(out->open(path.string(), specs[1], OIIO::ImageOutput::AppendSubimage));
        ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()) && out->close());
        const test::Outcome r = convolve(path.string(), dir / "parts");
        EXPECT_EQ(r.exit_code, 4) << r.stderr_text;
        EXPECT_NE(r.stderr_text.find("has several parts or subimages (0 (sky), 1 (ground))"), std::string::npos) << r.stderr_text;
    }
}

// Very thick fog ends, with the closed-form limit: everything is 0 (Tsv 1e160,
// from --beta 1e80 --distance 1e80), said in report.json; the kernel
// command returns at once at Tsv 1e154.
TEST(Hardening, ExtinguishingFogEndsWithItsLimit) {
    const fs::path dir = test::scratch_dir("thick");
    const std::string input = sky(dir, 64);
    const auto t0 = std::chrono::steady_clock::now();
    const test::Outcome r = test::spawn(kFogmap, {"convolve", input, "-o", (dir / "out").string(), "--beta", "1e80", "--distance", "1e80", "-q"});
    ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
    for (const char* f : {"fogged.exr", "airlight.exr", "irradiance.exr"})
        for (float v : test::read_rgb((dir / "out" / f).string()).rgb) ASSERT_EQ(v, 0.0f) << f;
    std::ifstream report(dir / "out" / "report.json");
    EXPECT_NE(std::string(std::istreambuf_iterator<char>(report), {}).find("the environment is extinguished"), std::string::npos);
    EXPECT_EQ(test::spawn(kFogmap, {"kernel", "--tsv", "1e154", "--lmax", "8"}).exit_code, 0);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 30.0);
}
