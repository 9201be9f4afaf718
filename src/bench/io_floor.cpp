#include "bench/io_floor.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfThreading.h>

#include <chrono>
#include <filesystem>

#include "core/cpu_time.h"
#include "core/parallel.h"
#include "io/output_safety.h"

namespace fs = std::filesystem;

namespace fogmap {
namespace {

// A scanline file's pixels, every channel at its own type, and the frame buffer that reads or writes them.
struct Pixels {
    std::vector<char> bytes;
    Imf::FrameBuffer frame;
};

Pixels frame_for(const Imf::Header& header) {
    Pixels p;
    const Imath::Box2i window = header.dataWindow();
    const size_t width = static_cast<size_t>(window.max.x - window.min.x + 1), height = static_cast<size_t>(window.max.y - window.min.y + 1);
    size_t pixel_bytes = 0;
    for (auto c = header.channels().begin(); c != header.channels().end(); ++c) pixel_bytes += c.channel().type == Imf::HALF ? 2 : 4;
    p.bytes.resize(pixel_bytes * width * height);
    size_t offset = 0;
    for (auto c = header.channels().begin(); c != header.channels().end(); ++c) {
        const size_t size = c.channel().type == Imf::HALF ? 2 : 4;
        // Planar: each channel its own plane, origin shifted to the data window's corner.
        char* plane = p.bytes.data() + offset * width * height;
        char* origin = plane - (static_cast<std::ptrdiff_t>(window.min.x) + static_cast<std::ptrdiff_t>(window.min.y) * static_cast<std::ptrdiff_t>(width)) *
                                   static_cast<std::ptrdiff_t>(size);
        p.frame.insert(c.name(), Imf::Slice(c.channel().type, origin, size, size * width));
        offset += size;
    }
    return p;
}

}  // namespace

IoFloor measure_io_floor(const std::string& input, const std::string& run_folder, const std::string& scratch) {
    using Clock = std::chrono::steady_clock;
    IoFloor floor;
    Imf::setGlobalThreadCount(thread_count());  // as the run: OpenEXR's pool on every core
    {
        const double cpu = process_cpu_seconds();
        const auto t = Clock::now();
        Imf::InputFile in(input.c_str());
        Pixels p = frame_for(in.header());
        in.setFrameBuffer(p.frame);
        const Imath::Box2i w = in.header().dataWindow();
        in.readPixels(w.min.y, w.max.y);
        floor.read_seconds = seconds_since(t);
        floor.cpu_seconds += process_cpu_seconds() - cpu;
    }
    fs::create_directories(scratch);
    for (const auto& entry : fs::recursive_directory_iterator(run_folder)) {
        if (!entry.is_regular_file() || entry.path().extension() != ".exr") continue;
        Imf::InputFile in(entry.path().c_str());
        if (in.header().hasTileDescription()) {
            floor.skipped.push_back(fs::relative(entry.path(), run_folder).string());
            continue;
        }
        Pixels p = frame_for(in.header());
        in.setFrameBuffer(p.frame);
        const Imath::Box2i w = in.header().dataWindow();
        in.readPixels(w.min.y, w.max.y);
        const fs::path target = fs::path(scratch) / ("floor_" + std::to_string(floor.files) + ".exr");
        const double cpu = process_cpu_seconds();
        const auto t = Clock::now();
        {
            Imf::OutputFile out(target.c_str(), in.header());
            out.setFrameBuffer(p.frame);
            out.writePixels(w.max.y - w.min.y + 1);
        }
        sync_file(target);  // as the run's staging does before each rename
        floor.write_seconds += seconds_since(t);
        floor.cpu_seconds += process_cpu_seconds() - cpu;
        floor.bytes += fs::file_size(target);
        ++floor.files;
    }
    std::error_code ec;
    fs::remove_all(scratch, ec);
    return floor;
}

}  // namespace fogmap
