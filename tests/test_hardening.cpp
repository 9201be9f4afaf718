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
    EXPECT_NE(r.stderr_text.find(path.string() + ": is 32768x16384 (536870912 pixels), more than max_pixels 134217728 (fogmap convolve --max-pixels)"), std::string::npos) << r.stderr_text;
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
    // --max-pixels lowers the limit.
    const std::string small = test::write_latlong(dir, "small.exr", 64, 32, [](const double*) { return 1.0; });
    const test::Outcome limited = convolve(small, dir / "out2", {"--max-pixels", "1000"});
    EXPECT_EQ(limited.exit_code, 4);
    EXPECT_NE(limited.stderr_text.find("more than max_pixels 1000"), std::string::npos) << limited.stderr_text;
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

// ---- Second round (each of these failed before its fix) ----

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfOutputFile.h>
#include <sys/sysmacros.h>

#include "io/output_safety.h"
#include "prt/mesh.h"
#include "prt/transfer.h"

namespace {

std::string read_text(const fs::path& path) {
    std::ifstream f(path);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

// A MERL .binary whose every bin holds `value`, except the first `marked`
// bins of each channel, which hold -1 (MERL's "not measured").
std::string write_merl(const fs::path& path, double value, size_t marked = 0) {
    std::ofstream f(path, std::ios::binary);
    const int32_t dims[3] = {90, 90, 180};
    f.write(reinterpret_cast<const char*>(dims), sizeof dims);
    const size_t bins = 90 * 90 * 180;
    std::vector<double> channel(bins, value);
    for (size_t i = 0; i < marked; ++i) channel[i] = -1.0;
    for (int c = 0; c < 3; ++c) f.write(reinterpret_cast<const char*>(channel.data()), static_cast<std::streamsize>(bins * sizeof(double)));
    return path.string();
}

}  // namespace

// Tsv -> 0 has a closed form: kernel and convolve at Tsv 1e-150 end in
// seconds (they ran for ever), with Lambda_0 = (pi^2 / 4) Tsv.
TEST(Hardening, VanishingThicknessEnds) {
    const fs::path dir = test::scratch_dir("tiny-tsv");
    const fs::path json = dir / "kernel.json";
    test::Spawn how;
    how.timeout_ms = 60000;
    how.stdout_path = json.string();
    const test::Outcome k = test::spawn(kFogmap, {"kernel", "--tsv", "1e-150", "--lmax", "4"}, how);
    ASSERT_FALSE(k.timed_out);
    ASSERT_EQ(k.exit_code, 0) << k.stderr_text;
    const auto lambda = nlohmann::json::parse(read_text(json)).at("lambda");
    EXPECT_NEAR(lambda[0].get<double>() / 1e-150, 2.4674011002723395, 1e-9);
    test::Spawn slow;
    slow.timeout_ms = 60000;
    const test::Outcome c = test::spawn(kFogmap, {"convolve", sky(dir, 64), "-o", (dir / "out").string(), "--tsv", "1e-150", "-q"}, slow);
    EXPECT_FALSE(c.timed_out);
    EXPECT_EQ(c.exit_code, 0) << c.stderr_text;
}

// An output path that names a FIFO, a device or a folder is refused (exit 5)
// and left as it was; a symlink is written through and stays a symlink.
TEST(Hardening, OutputsNeverReplaceSpecialFiles) {
    const fs::path dir = test::scratch_dir("special");
    const std::string mesh = "/usr/share/assimp/models/OFF/Cube.off";
    ASSERT_TRUE(fs::exists(mesh));
    const fs::path fifo = dir / "fifo.bin";
    ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
    // A character device of our own (the null device's numbers), where we may make one.
    const fs::path device = dir / "device.bin";
    const bool have_device = mknod(device.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0;
    std::vector<fs::path> specials = {fifo};
    if (have_device) specials.push_back(device);
    for (const fs::path& target : specials) {
        const test::Outcome t = test::spawn(kFogmap, {"transfer", mesh, "-o", target.string(), "--rays", "64", "-q"});
        EXPECT_EQ(t.exit_code, 5) << t.stderr_text;
        EXPECT_NE(t.stderr_text.find("is not a regular file"), std::string::npos) << t.stderr_text;
        for (const char* table : {"table.binary", "table.exr"}) {
            const fs::path save = dir / (target.stem().string() + "-" + table);
            fs::remove(save);
            ASSERT_EQ(target == fifo ? mkfifo(save.c_str(), 0644) : mknod(save.c_str(), S_IFCHR | 0666, makedev(1, 3)), 0);
            const test::Outcome b = test::spawn(kFogmap, {"brdf", "lambert:kd=0.5", "-o", (dir / "brdf").string(), "--save-table", save.string(), "--tsp", "1",
                                                          "--width", "16", "--theta-o", "2", "-q"});
            EXPECT_EQ(b.exit_code, 5) << b.stderr_text;
            EXPECT_FALSE(fs::is_regular_file(save)) << save;
        }
    }
    EXPECT_TRUE(fs::is_fifo(fifo));
    if (have_device) {
        EXPECT_TRUE(fs::is_character_file(device));
    }
    // A folder: named as one.
    const test::Outcome d = test::spawn(kFogmap, {"transfer", mesh, "-o", dir.string(), "--rays", "64", "-q"});
    EXPECT_EQ(d.exit_code, 5);
    EXPECT_NE(d.stderr_text.find(dir.string() + ": is a folder"), std::string::npos) << d.stderr_text;
    // A symlink to a file: the file gets the output, the link stays.
    const fs::path real = dir / "real.bin", link = dir / "link.bin";
    std::ofstream(real) << "old";
    fs::create_symlink(real, link);
    const test::Outcome s = test::spawn(kFogmap, {"transfer", mesh, "-o", link.string(), "--rays", "64", "-q"});
    EXPECT_EQ(s.exit_code, 0) << s.stderr_text;
    EXPECT_TRUE(fs::is_symlink(link));
    EXPECT_GT(fs::file_size(real), 3u);
}

// A 178-byte PLY whose header claims 2e9 vertices and faces is refused from
// its header (exit 4) in an address space of 2 GB; it once took 23 GB.
TEST(Hardening, MeshHeaderClaimsAreCheckedAgainstTheFile) {
    const fs::path dir = test::scratch_dir("ply");
    const fs::path ply = dir / "huge.ply";
    std::ofstream(ply) << "ply\nformat ascii 1.0\nelement vertex 2000000000\nproperty float x\nproperty float y\nproperty float z\n"
                          "element face 2000000000\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n";
    const fs::path off = dir / "huge.off";
    std::ofstream(off) << "OFF\n2000000000 2000000000 0\n0 0 0\n";
    for (const fs::path& mesh : {ply, off}) {
        test::Spawn how;
        how.address_space_limit = 2l << 30;
        how.timeout_ms = 60000;
        const test::Outcome r = test::spawn(kFogmap, {"transfer", mesh.string(), "-o", (dir / "t.bin").string(), "-q"}, how);
        EXPECT_EQ(r.exit_code, 4) << r.stderr_text;
        EXPECT_NE(r.stderr_text.find(mesh.string() + ": its header claims 2000000000 vertices"), std::string::npos) << r.stderr_text;
    }
    // A FIFO is not a mesh: said so, not "no such file".
    const fs::path fifo = dir / "mesh.ply";
    ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
    const test::Outcome f = test::spawn(kFogmap, {"transfer", fifo.string(), "-o", (dir / "t.bin").string(), "-q"});
    EXPECT_EQ(f.exit_code, 3);
    EXPECT_NE(f.stderr_text.find("is not a regular file"), std::string::npos) << f.stderr_text;
}

// Signals ignored when the run starts stay ignored: nohup's SIGHUP and a
// background job's SIGINT neither abort the run nor remove its outputs.
TEST(Hardening, IgnoredSignalsStayIgnored) {
    const fs::path dir = test::scratch_dir("nohup");
    const std::string input = sky(dir, 512);
    for (int sig : {SIGHUP, SIGINT}) {
        const fs::path out = dir / ("out" + std::to_string(sig));
        test::Spawn how;
        how.ignored = {sig};
        how.signal = sig;
        how.ready = [&] { return fs::exists(out); };
        const test::Outcome r = test::spawn(kFogmap, {"convolve", input, "-o", out.string(), "--tsv", "0.5", "-q", "--outputs", "fogged,report"}, how);
        EXPECT_EQ(r.exit_code, 0) << "signal " << sig << ": " << r.stderr_text;
        EXPECT_EQ(entries(out), (std::vector<std::string>{"fogged.exr", "report.json"}));
    }
}

// The commit and the signal watcher exclude each other: a signal during a
// commit waits for it (the set is whole), and the message says what was
// left. Checked in a child process: SIGTERM while DeferInterrupts is held.
TEST(Hardening, SignalWaitsForTheCommit) {
    const fs::path dir = test::scratch_dir("commit");
    const fs::path partial = dir / ".partial", committed = dir / "committed.txt", log = dir / "stderr.txt";
    for (bool leave_partial : {false, true}) {
        fs::remove_all(partial);
        fs::remove(committed);
        const pid_t pid = fork();
        if (pid == 0) {
            const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            dup2(fd, STDERR_FILENO);
            install_interrupt_cleanup("commit-test");
            fs::create_directories(partial);
            if (leave_partial) std::ofstream(partial / "half.exr") << "half";
            const RemoveOnInterrupt guard(partial);
            {
                const DeferInterrupts commit;
                kill(getpid(), SIGTERM);
                std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the renames, as slow as they get
                std::ofstream(committed) << "the whole set";
            }
            std::this_thread::sleep_for(std::chrono::seconds(10));  // the watcher exits first
            _exit(0);
        }
        int status = 0;
        waitpid(pid, &status, 0);
        EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 143) << status;
        EXPECT_TRUE(fs::exists(committed)) << "the signal cut the commit short";
        EXPECT_FALSE(fs::exists(partial));
        const std::string message = read_text(log);
        EXPECT_NE(message.find(leave_partial ? "partial outputs removed" : "no partial output was left"), std::string::npos) << message;
    }
}

// A rerun with fewer outputs leaves no file of the earlier set: convolve's
// specular_s0064.exr, brdf's effective_t*.exr at Tsp no longer asked for.
TEST(Hardening, RerunLeavesNoStaleOutputs) {
    const fs::path dir = test::scratch_dir("stale-set");
    const std::string input = sky(dir, 64);
    const fs::path out = dir / "out";
    ASSERT_EQ(test::spawn(kFogmap, {"convolve", input, "-o", out.string(), "--tsv", "0.5", "--phong", "64", "-q"}).exit_code, 0);
    ASSERT_TRUE(fs::exists(out / "specular_s0064.exr"));
    std::ofstream(out / "notes.txt") << "the user's own file";
    ASSERT_EQ(test::spawn(kFogmap, {"convolve", input, "-o", out.string(), "--tsv", "3", "--phong", "16", "-q"}).exit_code, 0);
    EXPECT_EQ(entries(out), (std::vector<std::string>{"airlight.exr", "fogged.exr", "irradiance.exr", "notes.txt", "report.json", "sh.json", "specular_s0016.exr"}));
    const fs::path brdf = dir / "brdf";
    for (const char* tsp : {"1,2", "5"})
        ASSERT_EQ(test::spawn(kFogmap, {"brdf", "lambert:kd=0.5", "-o", brdf.string(), "--tsp", tsp, "--width", "16", "--theta-o", "2", "-q"}).exit_code, 0);
    EXPECT_EQ(entries(brdf), (std::vector<std::string>{"brdf.json", "effective_t5.exr", "slices.exr"}));

    // The earlier set is what its report.json lists (a lobe's file too), but
    // never the run's own input, nor a path that climbs out of the folder.
    const fs::path lobes = dir / "lobes";
    ASSERT_EQ(test::spawn(kFogmap, {"convolve", input, "-o", lobes.string(), "--tsv", "0.5", "--lobes", "cosine,vmf:kappa=50", "-q"}).exit_code, 0);
    ASSERT_TRUE(fs::exists(lobes / "vmf_kappa50.exr"));
    const fs::path inside = lobes / "map.exr";
    fs::copy_file(input, inside);
    std::ofstream(dir / "outside.txt") << "not the set's";
    {
        std::string report = read_text(lobes / "report.json");
        const std::string files = "\"files\": [";
        report.insert(report.find(files) + files.size(), "{\"file\": \"map.exr\", \"bytes\": 1}, {\"file\": \"../outside.txt\", \"bytes\": 1}, ");
        std::ofstream(lobes / "report.json") << report;
    }
    ASSERT_EQ(test::spawn(kFogmap, {"convolve", inside.string(), "-o", lobes.string(), "--tsv", "0.5", "--lobes", "cosine", "-q"}).exit_code, 0);
    EXPECT_EQ(entries(lobes), (std::vector<std::string>{"airlight.exr", "fogged.exr", "irradiance.exr", "map.exr", "report.json", "sh.json"}));
    EXPECT_TRUE(fs::exists(dir / "outside.txt"));
}

// A file shorter than its header's pixels can be at its codec's largest
// ratio is refused at once (exit 3), before decoding: a 16384x8192 header
// over a few lines of data, and a 2048x1024 ZIP file cut to 4 KB.
TEST(Hardening, TruncatedImagesAreRefusedFromTheirSize) {
    const fs::path dir = test::scratch_dir("truncated");
    const fs::path big = dir / "big.exr";
    {
        Imf::Header header(16384, 8192);
        header.compression() = Imf::ZIP_COMPRESSION;
        for (const char* c : {"R", "G", "B"}) header.channels().insert(c, Imf::Channel(Imf::HALF));
        Imf::OutputFile file(big.c_str(), header);
        std::vector<half> row(16384 * 3 * 16, half(1.0f));
        Imf::FrameBuffer frame;
        for (int c = 0; c < 3; ++c)
            frame.insert(c == 0 ? "R" : c == 1 ? "G" : "B", Imf::Slice(Imf::HALF, reinterpret_cast<char*>(row.data() + c), 6, 0));
        file.setFrameBuffer(frame);
        file.writePixels(16);  // one line block of 512; the file is closed here
    }
    const std::string cut = test::write_latlong(dir, "cut.exr", 2048, 1024, [](const double* d) { return 1.0 + d[1]; });
    {
        std::error_code ec;
        fs::resize_file(cut, 4096, ec);
        ASSERT_FALSE(ec);
    }
    for (const std::string& path : {big.string(), cut}) {
        const auto t0 = std::chrono::steady_clock::now();
        const test::Outcome r = convolve(path, dir / "out");
        EXPECT_EQ(r.exit_code, 3) << r.stderr_text;
        EXPECT_NE(r.stderr_text.find(path + ": its header says"), std::string::npos) << r.stderr_text;
        EXPECT_NE(r.stderr_text.find("truncated or damaged"), std::string::npos) << r.stderr_text;
        EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
    }
    // A batch checks every input first: a bad third input leaves no set at all.
    const fs::path batch = dir / "batch";
    const std::string a = sky(dir, 64), b = test::write_latlong(dir, "second.exr", 64, 32, [](const double*) { return 2.0; });
    const test::Outcome r = test::spawn(kFogmap, {"convolve", a, b, cut, "-o", batch.string(), "--tsv", "0.5", "-q"});
    EXPECT_EQ(r.exit_code, 3) << r.stderr_text;
    EXPECT_FALSE(fs::exists(batch / "sky" / "fogged.exr"));
    EXPECT_FALSE(fs::exists(batch / "second" / "fogged.exr"));
}

// What goes to standard output must arrive: kernel's JSON into /dev/full
// exits 5 and says so (it exited 0 with the JSON lost).
TEST(Hardening, LostStandardOutputFails) {
    test::Spawn how;
    how.stdout_path = "/dev/full";
    const test::Outcome r = test::spawn(kFogmap, {"kernel", "--tsv", "0.5", "--lmax", "2000"}, how);
    EXPECT_EQ(r.exit_code, 5) << r.stderr_text;
    EXPECT_NE(r.stderr_text.find("cannot write to standard output"), std::string::npos) << r.stderr_text;
}

// A shell's `ulimit -f` leaves SIGXFSZ at its default, which killed the run
// (exit 153) with its staging folder and lock left behind: now the write
// fails as on a full disk (exit 5) and nothing is left.
TEST(Hardening, FileSizeLimitFailsTheWrite) {
    const fs::path dir = test::scratch_dir("xfsz");
    const std::string input = sky(dir, 256);
    const fs::path out = dir / "out";
    test::Spawn how;
    how.file_size_limit = 64 * 1024;
    how.default_sigxfsz = true;
    const test::Outcome r = test::spawn(kFogmap, {"convolve", input, "-o", out.string(), "--tsv", "0.5", "-q", "--compression", "none"}, how);
    EXPECT_EQ(r.exit_code, 5) << r.stderr_text;
    EXPECT_EQ(entries(out), std::vector<std::string>{});
}

// Channels that are not colour (X,Y,Z; R,G,B,Z) are refused (exit 4), not
// read as a grey map from Y or as R,G,B with Z dropped.
TEST(Hardening, NonColourChannelsAreRefused) {
    const fs::path dir = test::scratch_dir("xyz");
    for (const std::vector<std::string>& names : {std::vector<std::string>{"X", "Y", "Z"}, std::vector<std::string>{"R", "G", "B", "Z"}}) {
        OIIO::ImageSpec spec(64, 32, static_cast<int>(names.size()), OIIO::TypeDesc::FLOAT);
        spec.channelnames = names;
        const test::Outcome r = convolve(write_exr_spec(dir / (std::to_string(names.size()) + ".exr"), spec), dir / "out");
        EXPECT_EQ(r.exit_code, 4) << r.stderr_text;
        EXPECT_NE(r.stderr_text.find("are not colour channels"), std::string::npos) << r.stderr_text;
    }
}

// BRDF input: values too large for float slices are refused (exit 4; they
// gave Inf and NaN), MERL's unmeasured bins (-1) are read as 0, counted and
// warned about (they were refused), and identical runs write identical bytes.
TEST(Hardening, BrdfInputExtremesAndDeterminism) {
    const fs::path dir = test::scratch_dir("brdf-input");
    const std::vector<std::string> small = {"--tsp", "1", "--width", "16", "--theta-o", "2", "-q"};
    auto brdf = [&](const std::string& input, const fs::path& out) {
        std::vector<std::string> args{"brdf", input, "-o", out.string()};
        args.insert(args.end(), small.begin(), small.end());
        return test::spawn(kFogmap, args);
    };
    for (const std::string& input : {write_merl(dir / "huge.binary", 1e300), std::string("lambert:kd=1e300")}) {
        const test::Outcome r = brdf(input, dir / "huge");
        EXPECT_EQ(r.exit_code, 4) << r.stderr_text;
        EXPECT_NE(r.stderr_text.find("larger than any BRDF"), std::string::npos) << r.stderr_text;
    }
    const test::Outcome m = brdf(write_merl(dir / "measured.binary", 0.3, 1000), dir / "measured");
    ASSERT_EQ(m.exit_code, 0) << m.stderr_text;
    EXPECT_NE(m.stderr_text.find("1000 of 1458000 bins are marked unmeasured"), std::string::npos) << m.stderr_text;
    const auto j = nlohmann::json::parse(read_text(dir / "measured" / "brdf.json"));
    EXPECT_EQ(j.at("unmeasured_bins").get<int>(), 1000);
    for (float v : test::read_rgb((dir / "measured" / "effective_t1.exr").string()).rgb) ASSERT_TRUE(std::isfinite(v) && v >= 0);
    ASSERT_EQ(brdf("lambert:kd=0.5", dir / "first").exit_code, 0);
    ASSERT_EQ(brdf("lambert:kd=0.5", dir / "second").exit_code, 0);
    for (const char* f : {"slices.exr", "effective_t1.exr", "brdf.json"}) EXPECT_EQ(read_text(dir / "first" / f), read_text(dir / "second" / f)) << f;
}

// An inside-out mesh (clockwise winding, no normals: OFF/Wuson.off) is
// turned the right way out and said so; 1915 of its 2117 vertices had zero
// transfer. Progress states the ray count before the work.
TEST(Hardening, InsideOutMeshIsTurned) {
    const fs::path dir = test::scratch_dir("wuson");
    const std::string mesh = "/usr/share/assimp/models/OFF/Wuson.off";
    ASSERT_TRUE(fs::exists(mesh));
    const fs::path out = dir / "wuson.bin";
    const test::Outcome r = test::spawn(kFogmap, {"transfer", mesh, "-o", out.string(), "--rays", "256"});
    ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
    EXPECT_NE(r.stderr_text.find("is inside out"), std::string::npos) << r.stderr_text;
    EXPECT_NE(r.stderr_text.find("2117 vertices x 256 rays x 1 pass = 5.42e+05 rays"), std::string::npos) << r.stderr_text;
    TriangleMesh loaded;
    Transfer t;
    read_transfer(out.string(), loaded, t);
    const int k = t.bands * t.bands;
    size_t dark = 0;
    for (size_t v = 0; v < loaded.positions.size(); ++v) dark += t.coefficients[v * k] <= 0.0f;
    EXPECT_LT(dark, loaded.positions.size() / 10) << dark << " of " << loaded.positions.size() << " vertices get no light";  // 181 (OBJ/WusonOBJ.obj: 175)
    // The file's own normals against its winding (STL facet normals: 1242 of 2117 here): warned, as half of it renders black.
    const test::Outcome stl = test::spawn(kFogmap, {"transfer", "/usr/share/assimp/models/STL/Wuson.stl", "-o", (dir / "stl.bin").string(), "--rays", "64", "-q"});
    EXPECT_EQ(stl.exit_code, 0) << stl.stderr_text;
    EXPECT_NE(stl.stderr_text.find("of its normals point against its triangles"), std::string::npos) << stl.stderr_text;
}

// Error figures never claim more than they reach: Tsv 300 underflows float
// and says so (the warnings were empty), report.json states a bound only
// where it is met and no estimate where none was made, and the run-time
// basis is "met" only if its maps are.
TEST(Hardening, ErrorFiguresSayWhatTheyReach) {
    const fs::path dir = test::scratch_dir("figures");
    const std::string input = sky(dir, 128);
    const test::Outcome r = test::spawn(kFogmap, {"convolve", input, "-o", (dir / "deep").string(), "--tsv", "300", "-q"});
    ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
    const auto report = nlohmann::json::parse(read_text(dir / "deep" / "report.json"));
    ASSERT_EQ(report.at("warnings").size(), 1u) << report.at("warnings");
    EXPECT_NE(report.at("warnings")[0].get<std::string>().find("underflow float"), std::string::npos);
    const test::Outcome d = test::spawn(kFogmap, {"convolve", input, "-o", (dir / "d").string(), "--tsv", "0.5", "-q", "--outputs", "fogged,specular,report"});
    ASSERT_EQ(d.exit_code, 0) << d.stderr_text;
    const auto outputs = nlohmann::json::parse(read_text(dir / "d" / "report.json")).at("outputs");
    for (const auto& o : outputs) {
        if (!o.contains("method") || o.at("file").get<std::string>().rfind("runtime/", 0) == 0) continue;
        EXPECT_TRUE(o.contains("error_bound") && o.contains("error_estimate")) << o;
        if (o.at("method") == "stencil") {
            EXPECT_TRUE(o.at("error_estimate").is_null()) << o;
        }
        if (!o.at("error_bound").is_null()) {
            EXPECT_EQ(o.at("error_bound").get<double>(), 1e-3) << o;
        }
    }
    // --tolerance 1e-5 widens the airlight's near field, but its pixel
    // integrals reach 3e-5 (the prefilters' 1e-4): said so, and no bound
    // stated (it was silent, with the same bytes as at 1e-3).
    const test::Outcome t = test::spawn(kFogmap, {"convolve", input, "-o", (dir / "tight").string(), "--tsv", "0.5", "-q", "--outputs", "airlight,irradiance,report",
                                                  "--tolerance", "1e-5"});
    ASSERT_EQ(t.exit_code, 0) << t.stderr_text;
    const auto tight = nlohmann::json::parse(read_text(dir / "tight" / "report.json"));
    EXPECT_NE(tight.at("warnings").dump().find("is below what the airlight's pixel integrals reach"), std::string::npos) << tight.at("warnings");
    EXPECT_TRUE(tight.at("outputs")[0].at("error_bound").is_null()) << tight.at("outputs")[0];
    EXPECT_GE(tight.at("outputs")[0].at("error_estimate").get<double>(), 3e-5) << tight.at("outputs")[0];
    // The prefilters' floor too (Phong s = 16 measured 5.9e-5 there while its ladder saw 1e-7).
    EXPECT_NE(tight.at("warnings").dump().find("is below what the prefilters' pixel integrals reach"), std::string::npos) << tight.at("warnings");
    EXPECT_TRUE(tight.at("outputs")[1].at("error_bound").is_null()) << tight.at("outputs")[1];
}

// runtime.json's "met" holds only if the kernels' fit and every basis map do
// (it said true beside a map_error of 1.36e-3 > X on a 64x32 map).
TEST(Hardening, RuntimeBasisIsMetOnlyWithItsMaps) {
    const fs::path dir = test::scratch_dir("runtime-met");
    const std::string input = sky(dir, 128);
    const test::Outcome d = test::spawn(kFogmap, {"convolve", input, "-o", (dir / "d").string(), "--tsv", "0.5", "-q", "--outputs", "runtime,report",
                                                  "--tsv-range", "0.4:0.6", "--tvp-range", "0:1", "--phong", "16"});
    ASSERT_EQ(d.exit_code, 0) << d.stderr_text;
    const auto runtime = nlohmann::json::parse(read_text(dir / "d" / "runtime.json"));
    const bool maps_met = runtime.at("map_error").get<double>() <= 1e-3;
    EXPECT_EQ(runtime.at("met").get<bool>(), runtime.at("kernels_met").get<bool>() && maps_met) << runtime.at("map_error");
    const std::string warnings = nlohmann::json::parse(read_text(dir / "d" / "report.json")).at("warnings").dump();
    EXPECT_EQ(warnings.find("its basis maps reach") != std::string::npos, !maps_met) << warnings;
}

// Out of memory is the input's size, not a bug: exit 4 naming the input (it
// was exit 1, "internal error: std::bad_alloc"). A 4096x2048 map in an
// address space of 700 MB passes the header's check against the machine's
// memory and fails in the work.
TEST(Hardening, OutOfMemoryNamesTheInput) {
    const fs::path dir = test::scratch_dir("oom");
    const std::string input = test::write_latlong(dir, "large.exr", 4096, 2048, [](const double* d) { return 1.0 + d[1]; });
    test::Spawn how;
    how.address_space_limit = 700l << 20;
    const test::Outcome r = test::spawn(kFogmap, {"convolve", input, "-o", (dir / "out").string(), "--tsv", "0.5", "-q"}, how);
    EXPECT_EQ(r.exit_code, 4) << r.stderr_text;
    EXPECT_NE(r.stderr_text.find("out of memory working on " + input), std::string::npos) << r.stderr_text;
    EXPECT_EQ(entries(dir / "out"), std::vector<std::string>{});
}
