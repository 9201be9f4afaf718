#include "io/image_io.h"

#include <dlfcn.h>
#include <OpenColorIO/OpenColorIO.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfTiledOutputFile.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfThreading.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <functional>
#include <cstdlib>
#include <cstring>
#include <cerrno>
#include <filesystem>
#include <map>
#include <memory>

#include "core/error.h"
#include "core/parallel.h"
#include "io/output_safety.h"

namespace OCIO = OCIO_NAMESPACE;
namespace fs = std::filesystem;


namespace fogmap {
namespace {

[[noreturn]] void fail(Error::Kind kind, const std::string& message) { throw Error(kind, message); }

// The folder of the shared library this code is in (PREFIX/lib when installed).
std::string library_dir() {
    Dl_info info{};
    if (dladdr(reinterpret_cast<void*>(&data_dir), &info) == 0 || !info.dli_fname) return "";
    std::error_code ec;
    const fs::path lib = fs::canonical(info.dli_fname, ec);
    return ec ? std::string() : lib.parent_path().string();
}

std::string executable_dir() {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    return ec ? std::string() : exe.parent_path().string();
}

OCIO::ConstConfigRcPtr load_config(const ColorOptions& color, std::string& used) {
    std::string path = color.ocio_config;
    std::string named = "ocio_config";  // where the path came from, for the message
    if (path.empty()) {
        const char* env = std::getenv("OCIO");
        path = (env && *env) ? env : bundled_ocio_config();
        named = (env && *env) ? "$OCIO" : "the bundled OCIO config";
    }
    if (path.empty()) fail(Error::Kind::InvalidArgument, "no OCIO config: set $OCIO or the ocio_config option (fogmap --ocio-config FILE)");
    try {
        used = path;
        return OCIO::Config::CreateFromFile(path.c_str());
    } catch (const OCIO::Exception& e) {
        fail(Error::Kind::InvalidArgument, named + " " + path + ": " + e.what());
    }
}

bool is_cube_map(const OIIO::ImageSpec& spec) {
    if (spec.get_int_attribute("envmap", -1) == 1 || spec.get_int_attribute("openexr:envmap", -1) == 1) return true;
    const std::string format = spec.get_string_attribute("textureformat");
    return format.find("CubeFace") != std::string::npos;
}

}  // namespace

std::string data_dir() {
    // $FOGMAP_DATA; beside this library as installed (PREFIX/lib ->
    // PREFIX/share/fogmap, wherever the prefix was moved); beside the
    // executable as installed or in the build tree (build/share/fogmap);
    // the install prefix this library was configured with.
    std::vector<fs::path> candidates;
    if (const char* env = std::getenv("FOGMAP_DATA"); env && *env) candidates.emplace_back(env);
    if (const std::string dir = library_dir(); !dir.empty()) candidates.push_back(fs::path(dir) / FOGMAP_LIB_TO_DATA);
    if (const std::string dir = executable_dir(); !dir.empty()) {
        candidates.push_back(fs::path(dir) / "../share/fogmap");
        candidates.push_back(fs::path(dir) / "share/fogmap");
    }
    candidates.emplace_back(FOGMAP_INSTALL_DATA_DIR);
    std::error_code ec;
    for (const fs::path& c : candidates)
        if (fs::exists(c / "ocio/config.ocio", ec)) return fs::weakly_canonical(c, ec).string();
    return "";
}

std::string bundled_ocio_config() {
    const std::string dir = data_dir();
    return dir.empty() ? "" : (fs::path(dir) / "ocio/config.ocio").string();
}

size_t available_memory() {
    std::FILE* f = std::fopen("/proc/meminfo", "r");
    if (!f) return 0;
    char line[256];
    size_t kb = 0;
    while (std::fgets(line, sizeof line, f))
        if (std::sscanf(line, "MemAvailable: %zu kB", &kb) == 1) break;
    std::fclose(f);
    return kb * 1024;
}

namespace {

std::string gigabytes(double bytes) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f GB", bytes / 1e9);
    return buf;
}

// Which of the file's channels become R, G and B: R,G,B by name; else Y
// (or a single channel) for all three. Alpha is ignored, and said so.
std::array<int, 3> colour_channels(const std::string& path, const OIIO::ImageSpec& spec, ReadInfo& info) {
    auto find = [&](const char* name) {
        for (int c = 0; c < spec.nchannels; ++c)
            if (spec.channel_name(c) == name) return c;
        return -1;
    };
    std::string names;
    for (int c = 0; c < spec.nchannels; ++c) names += (c ? "," : "") + std::string(spec.channel_name(c));
    const int r = find("R"), g = find("G"), b = find("B"), y = find("Y");
    const bool alpha = spec.alpha_channel >= 0 || find("A") >= 0;
    // Named channels beyond R,G,B,Y and A (X,Y,Z; R,G,B,Z; depth, normals)
    // mean another kind of image: read as colour they would be silently wrong.
    if (r >= 0 || g >= 0 || b >= 0 || y >= 0) {
        std::string other;
        for (int c = 0; c < spec.nchannels; ++c) {
            const std::string n = spec.channel_name(c);
            if (n != "R" && n != "G" && n != "B" && n != "Y" && n != "A" && c != spec.alpha_channel) other += (other.empty() ? "" : ",") + n;
        }
        if (!other.empty())
            fail(Error::Kind::BadInput, path + ": has channels " + names + "; fogmap reads R,G,B or Y (alpha ignored), and " + other +
                                            " are not colour channels it knows (convert XYZ to RGB, or drop depth and other layers first)");
    }
    std::array<int, 3> pick;
    if (r >= 0 && g >= 0 && b >= 0) pick = {r, g, b};
    else if (y >= 0) pick = {y, y, y};
    else if (spec.nchannels == 1 || (spec.nchannels == 2 && alpha)) pick = {0, 0, 0};
    else if (spec.nchannels >= 3 && r < 0 && g < 0 && b < 0 && !alpha) pick = {0, 1, 2};  // unnamed channels: the first three
    else fail(Error::Kind::BadInput, path + ": has channels " + names + "; fogmap needs R,G,B, or Y (or one channel) for a grey map");
    if (alpha) info.warnings.push_back(path + ": its alpha channel is ignored (an environment map has no coverage)");
    return pick;
}

// The fewest bytes a file of this header can hold, from the codec's largest
// compression ratio (a constant image, measured with OpenImageIO 2.4 at
// 4096x2048: rle 63, zip 978, zips 564, pxr24 1283, piz 404, b44a 11, png
// 1024; each bound below has a margin over that) and, for OpenEXR, the
// offset table and chunk headers every line block or tile has. 0 where no
// bound is known (DWA, JPEG, TIFF). A shorter file is truncated: decoding it
// would take the whole header's memory and time before failing.
double minimum_file_bytes(const OIIO::ImageSpec& spec, const std::string& format) {
    const double raw = static_cast<double>(spec.width) * spec.height * spec.pixel_bytes(true);
    if (format == "openexr") {
        std::string compression = spec.get_string_attribute("compression", "none");
        compression = compression.substr(0, compression.find(':'));
        static const std::map<std::string, std::pair<int, double>> codecs = {  // lines per block, largest ratio
            {"none", {1, 1.0}},   {"rle", {1, 128.0}},   {"zips", {1, 1100.0}}, {"zip", {16, 1100.0}}, {"pxr24", {16, 1400.0}},
            {"piz", {32, 4096.0}}, {"b44", {32, 32.0}}, {"b44a", {32, 32.0}},  {"dwaa", {32, 0.0}},   {"dwab", {256, 0.0}}};
        const auto it = codecs.find(compression);
        const int lines = it == codecs.end() ? 256 : it->second.first;
        const double ratio = it == codecs.end() ? 0.0 : it->second.second;
        const bool tiled = spec.tile_width > 0 && spec.tile_height > 0;
        const double chunks = tiled ? std::ceil(static_cast<double>(spec.width) / spec.tile_width) * std::ceil(static_cast<double>(spec.height) / spec.tile_height)
                                    : std::ceil(static_cast<double>(spec.height) / lines);
        return chunks * (8.0 + (tiled ? 20.0 : 8.0)) + (ratio > 0 ? raw / ratio : 0.0);
    }
    if (format == "hdr")  // Radiance RLE: a 4-byte row header, then 4 components in runs of at most 127 (2 bytes each)
        return spec.width >= 8 && spec.width <= 32767 ? spec.height * (4.0 + 8.0 * std::ceil(spec.width / 127.0)) : 4.0 * spec.width * spec.height;
    if (format == "png") return raw / 1100.0;  // deflate's largest ratio is 1032
    return 0.0;
}

// Everything a map's header and file size can tell, before any pixel is
// decoded: the open input, its colour channels in `pick`. Throws Error
// naming the file (exit 3 or 4).
std::unique_ptr<OIIO::ImageInput> open_checked(const std::string& path, ReadInfo& info, size_t max_pixels, std::array<int, 3>& pick) {
    std::error_code ec;
    if (!fs::exists(path, ec)) fail(Error::Kind::UnreadableInput, path + ": no such file");
    if (fs::is_directory(path, ec)) fail(Error::Kind::UnreadableInput, path + ": is a directory, not an image");
    // A FIFO, a device or a socket would block or never end: refused before it is opened.
    if (!fs::is_regular_file(path, ec)) fail(Error::Kind::UnreadableInput, path + ": is not a regular file (a pipe, device or socket); give an image file");
    if (::access(path.c_str(), R_OK) != 0) fail(Error::Kind::UnreadableInput, path + ": cannot read: " + std::strerror(errno));
    OIIO::attribute("threads", thread_count());  // OIIO's decoder threads follow --threads too
    auto in = OIIO::ImageInput::open(path);
    if (!in) fail(Error::Kind::UnreadableInput, path + ": cannot read: " + OIIO::geterror());
    const OIIO::ImageSpec spec = in->spec();
    info.format = in->format_name();
    if (spec.deep) fail(Error::Kind::BadInput, path + ": is a deep image; fogmap needs a flat lat-long map");
    if (in->seek_subimage(1, 0)) {
        std::string parts;
        for (int i = 0; in->seek_subimage(i, 0); ++i) {
            const std::string name = in->spec().get_string_attribute("oiio:subimagename");
            parts += (i ? ", " : "") + std::to_string(i) + (name.empty() ? "" : " (" + name + ")");
        }
        fail(Error::Kind::BadInput, path + ": has several parts or subimages (" + parts + "); write the one to use to its own file");
    }
    in->seek_subimage(0, 0);
    if (is_cube_map(spec)) fail(Error::Kind::BadInput, path + ": is a cube map; fogmap needs a lat-long (2:1) environment map");
    if (spec.width < 1 || spec.height < 1 || spec.nchannels < 1) fail(Error::Kind::BadInput, path + ": empty image");
    // The sphere is the display window; pixels outside a smaller data window are unknown.
    if (spec.x != spec.full_x || spec.y != spec.full_y || spec.width != spec.full_width || spec.height != spec.full_height)
        fail(Error::Kind::BadInput, path + ": its data window (" + std::to_string(spec.width) + "x" + std::to_string(spec.height) + " at " + std::to_string(spec.x) +
                                        "," + std::to_string(spec.y) + ") is not its display window (" + std::to_string(spec.full_width) + "x" +
                                        std::to_string(spec.full_height) + "); a lat-long map must cover the whole sphere");
    if (spec.width != 2 * spec.height)
        fail(Error::Kind::BadInput, path + ": is " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                                        "; a lat-long environment map must be twice as wide as it is high");
    // The header alone must not decide how much memory is taken.
    const size_t pixels = static_cast<size_t>(spec.width) * spec.height;
    const std::string size = std::to_string(spec.width) + "x" + std::to_string(spec.height);
    if (pixels > max_pixels)
        fail(Error::Kind::BadInput, path + ": is " + size + " (" + std::to_string(pixels) + " pixels), more than max_pixels " + std::to_string(max_pixels) + " (fogmap convolve --max-pixels)");
    const double needed = static_cast<double>(pixels) * (4.0 * spec.nchannels + 12.0);
    if (const size_t free = available_memory(); free > 0 && needed > static_cast<double>(free))
        fail(Error::Kind::BadInput, path + ": is " + size + "; reading it needs " + gigabytes(needed) + " of memory and " + gigabytes(free) + " is available");
    if (const double least = minimum_file_bytes(spec, info.format), bytes = static_cast<double>(fs::file_size(path, ec)); !ec && bytes < least) {
        const std::string compression = info.format == "openexr" ? " " + std::string(spec.get_string_attribute("compression", "none")) + "-compressed" : "";
        fail(Error::Kind::UnreadableInput, path + ": its header says " + size + compression + ", which takes at least " + std::to_string(static_cast<long long>(least)) +
                                               " bytes, but the file has " + std::to_string(static_cast<long long>(bytes)) + ": it is truncated or damaged");
    }
    pick = colour_channels(path, spec, info);
    return in;
}

}  // namespace

void check_image(const std::string& path, size_t max_pixels) {
    ReadInfo info;
    std::array<int, 3> pick;
    open_checked(path, info, max_pixels, pick)->close();
}

Image read_image(const std::string& path, const ColorOptions& color, ReadInfo& info, size_t max_pixels) {
    std::array<int, 3> pick;
    const auto in = open_checked(path, info, max_pixels, pick);
    const OIIO::ImageSpec spec = in->spec();
    const size_t pixels = static_cast<size_t>(spec.width) * spec.height;
    const int channels = spec.nchannels;
    Image image;
    image.width = spec.width;
    image.height = spec.height;
    image.rgb.resize(image.pixels() * 3);
    if (pick == std::array<int, 3>{0, 1, 2}) {
        // RGB are the file's first three channels: decoded straight into the
        // image (at 16384x8192 a staging copy would be another 1.6 GB or more).
        if (!in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, image.rgb.data()))
            fail(Error::Kind::UnreadableInput, path + ": cannot decode: " + in->geterror());
    } else {
        std::vector<float> raw(pixels * channels);
        if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, raw.data()))
            fail(Error::Kind::UnreadableInput, path + ": cannot decode: " + in->geterror());
        for (size_t p = 0; p < image.pixels(); ++p)
            for (int c = 0; c < 3; ++c) image.rgb[3 * p + c] = raw[p * channels + pick[c]];
    }
    in->close();

    // Colour: --colorspace, else the file's own, else by bit depth.
    OCIO::ConstConfigRcPtr config = load_config(color, info.config);
    const bool is_float = spec.format.basetype == OIIO::TypeDesc::FLOAT || spec.format.basetype == OIIO::TypeDesc::HALF ||
                          spec.format.basetype == OIIO::TypeDesc::DOUBLE;
    std::string source = color.colorspace;
    info.colorspace_source = "option colorspace";
    if (source.empty()) {
        const std::string from_file = spec.get_string_attribute("oiio:ColorSpace");
        if (!from_file.empty() && config->getColorSpace(from_file.c_str())) {
            source = from_file;
            info.colorspace_source = "metadata";
        } else {
            if (!from_file.empty()) info.warnings.push_back(path + ": colour space '" + from_file + "' is not in the OCIO config; assumed " + (is_float ? "scene-linear" : "sRGB"));
            source = is_float ? config->getCanonicalName(OCIO::ROLE_SCENE_LINEAR) : "sRGB";
            info.colorspace_source = is_float ? "default for float data" : "default for integer data";
        }
    }
    if (!config->getColorSpace(source.c_str()))
        fail(Error::Kind::InvalidArgument, "colorspace: '" + source + "' is not in the OCIO config " + info.config);
    info.colorspace = config->getCanonicalName(source.c_str());
    const std::string linear = config->getCanonicalName(OCIO::ROLE_SCENE_LINEAR);
    if (info.colorspace != linear) {
        try {
            auto processor = config->getProcessor(info.colorspace.c_str(), linear.c_str())->getDefaultCPUProcessor();
            OCIO::PackedImageDesc desc(image.rgb.data(), image.width, image.height, 3);
            processor->apply(desc);
        } catch (const OCIO::Exception& e) {
            fail(Error::Kind::BadInput, path + ": colour conversion from " + info.colorspace + " failed: " + e.what());
        }
    }
    return image;
}

namespace {

Imf::Compression exr_compression(const std::string& name) {
    static const std::pair<const char*, Imf::Compression> table[] = {
        {"none", Imf::NO_COMPRESSION}, {"rle", Imf::RLE_COMPRESSION},   {"zips", Imf::ZIPS_COMPRESSION}, {"zip", Imf::ZIP_COMPRESSION},
        {"piz", Imf::PIZ_COMPRESSION},  {"pxr24", Imf::PXR24_COMPRESSION}, {"b44", Imf::B44_COMPRESSION},   {"b44a", Imf::B44A_COMPRESSION},
        {"dwaa", Imf::DWAA_COMPRESSION}, {"dwab", Imf::DWAB_COMPRESSION}};
    for (const auto& [n, c] : table)
        if (name == n) return c;
    fail(Error::Kind::InvalidArgument, "compression: unknown EXR compression '" + name + "'");
}

// The last step of every atomic write: the finished temporary file takes
// the target's name (or is removed, and the error names the target).
}  // namespace

// EXRs are written with OpenEXR itself: OpenImageIO stores an "envmap"
// attribute as a plain int, and engines look for the typed Envmap one.
namespace {
// Every EXR fogmap writes: `header` with `metadata`, written by `write` to a
// temporary file beside `path` that is renamed into place when complete.
void write_exr_atomically(const std::string& path, Imf::Header& header, const Metadata& metadata,
                          const std::function<void(const char* temp, const Imf::Header& header)>& write) {
    const fs::path target = output_file_target(path);
    const fs::path temp = target.parent_path() / ("." + target.stem().string() + ".tmp-" + std::to_string(getpid()) + ".exr");
    for (const auto& [k, v] : metadata.strings) header.insert(k, Imf::StringAttribute(v));
    for (const auto& [k, v] : metadata.floats) header.insert(k, Imf::FloatAttribute(v));
    for (const auto& [k, v] : metadata.ints) header.insert(k, Imf::IntAttribute(v));
    // OpenEXR compresses line blocks on its own thread pool; the bytes do
    // not depend on the thread count.
    if (Imf::globalThreadCount() != thread_count()) Imf::setGlobalThreadCount(thread_count());
    std::error_code ec;
    try {
        write(temp.c_str(), header);
    } catch (const std::exception& e) {
        fs::remove(temp, ec);
        fail(Error::Kind::OutputFailure, path + ": cannot write: " + e.what());
    }
    move_into_place(temp, target);
}

// A scanline EXR of `height` rows, its pixels put in the frame buffer by `add_slices`.
void write_scanline_exr(const std::string& path, Imf::Header& header, const Metadata& metadata, int height,
                        const std::function<void(Imf::FrameBuffer&)>& add_slices) {
    write_exr_atomically(path, header, metadata, [&](const char* temp, const Imf::Header& h) {
        Imf::OutputFile file(temp, h);
        Imf::FrameBuffer frame;
        add_slices(frame);
        file.setFrameBuffer(frame);
        file.writePixels(height);
    });
}

void add_envmap(Imf::Header& header, Envmap envmap) {
    if (envmap == Envmap::LatLong) Imf::addEnvmap(header, Imf::ENVMAP_LATLONG);
    if (envmap == Envmap::Cube) Imf::addEnvmap(header, Imf::ENVMAP_CUBE);
}

// An RGB image's values as the file's pixel type: float as they are, or
// half with values beyond 65504 clamped to it (counted in `clamped`).
struct RgbPixels {
    std::vector<half> halves;
    const float* floats = nullptr;
    char* base() const { return floats ? reinterpret_cast<char*>(const_cast<float*>(floats)) : reinterpret_cast<char*>(const_cast<half*>(halves.data())); }
};
RgbPixels rgb_pixels(const PixelBuffer& rgb, bool as_half, size_t& clamped) {
    RgbPixels p;
    if (!as_half) {
        p.floats = rgb.data();
        return p;
    }
    p.halves.resize(rgb.size());
    for (size_t i = 0; i < rgb.size(); ++i) {
        float v = rgb[i];
        if (v > 65504.0f) v = 65504.0f, ++clamped;
        else if (v < -65504.0f) v = -65504.0f, ++clamped;
        p.halves[i] = half(v);
    }
    return p;
}

void insert_rgb(Imf::FrameBuffer& frame, const RgbPixels& pixels, Imf::PixelType type, int width) {
    const size_t step = type == Imf::HALF ? sizeof(half) : sizeof(float);
    for (int c = 0; c < 3; ++c)
        frame.insert(c == 0 ? "R" : c == 1 ? "G" : "B", Imf::Slice(type, pixels.base() + c * step, 3 * step, 3 * step * width));
}
}  // namespace

size_t write_exr(const std::string& path, const Image& image, const Metadata& metadata, const WriteOptions& options) {
    Imf::Header header(image.width, image.height);
    header.compression() = exr_compression(options.compression);
    add_envmap(header, options.envmap);
    const Imf::PixelType type = options.half ? Imf::HALF : Imf::FLOAT;
    for (const char* c : {"R", "G", "B"}) header.channels().insert(c, Imf::Channel(type));
    size_t clamped = 0;
    const RgbPixels pixels = rgb_pixels(image.rgb, options.half, clamped);
    write_scanline_exr(path, header, metadata, image.height, [&](Imf::FrameBuffer& frame) { insert_rgb(frame, pixels, type, image.width); });
    return clamped;
}

size_t write_exr_mip_levels(const std::string& path, const std::vector<Image>& levels, const Metadata& metadata, const WriteOptions& options, int tile) {
    if (levels.empty()) throw std::logic_error(path + ": no levels");
    const Imf::TileDescription tiles(tile, tile, Imf::MIPMAP_LEVELS, Imf::ROUND_DOWN);
    Imf::Header header(levels[0].width, levels[0].height);
    header.setTileDescription(tiles);
    header.compression() = exr_compression(options.compression);
    add_envmap(header, options.envmap);
    const Imf::PixelType type = options.half ? Imf::HALF : Imf::FLOAT;
    for (const char* c : {"R", "G", "B"}) header.channels().insert(c, Imf::Channel(type));
    size_t clamped = 0;
    write_exr_atomically(path, header, metadata, [&](const char* temp, const Imf::Header& h) {
        Imf::TiledOutputFile file(temp, h);
        if (file.numLevels() != static_cast<int>(levels.size())) throw std::logic_error("expected " + std::to_string(file.numLevels()) + " mip levels");
        for (int level = 0; level < file.numLevels(); ++level) {
            const Image& image = levels[level];
            if (image.width != file.levelWidth(level) || image.height != file.levelHeight(level))
                throw std::logic_error("mip level " + std::to_string(level) + " is not the size OpenEXR gives it");
            const RgbPixels pixels = rgb_pixels(image.rgb, options.half, clamped);
            Imf::FrameBuffer frame;
            insert_rgb(frame, pixels, type, image.width);
            file.setFrameBuffer(frame);
            file.writeTiles(0, file.numXTiles(level) - 1, 0, file.numYTiles(level) - 1, level);
        }
    });
    return clamped;
}

void write_exr_channels(const std::string& path, int width, int height, int channels, const std::vector<float>& values, const std::string& prefix,
                        const Metadata& metadata) {
    if (values.size() != static_cast<size_t>(width) * height * channels) throw std::logic_error(path + ": channel data of the wrong size");
    Imf::Header header(width, height);
    header.compression() = Imf::ZIP_COMPRESSION;  // lossless: these are numbers, not pictures
    std::vector<std::string> names;
    for (int c = 0; c < channels; ++c) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%s%02d", prefix.c_str(), c);
        names.push_back(buf);
        header.channels().insert(buf, Imf::Channel(Imf::FLOAT));
    }
    write_scanline_exr(path, header, metadata, height, [&](Imf::FrameBuffer& frame) {
        char* base = reinterpret_cast<char*>(const_cast<float*>(values.data()));
        const size_t step = sizeof(float);
        for (int c = 0; c < channels; ++c) frame.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * step, channels * step, channels * step * width));
    });
}

void write_file(const std::string& path, const void* data, size_t size) {
    const fs::path target = output_file_target(path);
    const fs::path temp = target.parent_path() / ("." + target.filename().string() + ".tmp-" + std::to_string(getpid()));
    std::error_code ec;
    FILE* f = std::fopen(temp.c_str(), "wb");
    int reason = f ? 0 : errno;
    const bool written = f && std::fwrite(data, 1, size, f) == size;
    if (f && !written) reason = errno;
    const bool closed = f && std::fclose(f) == 0;
    if (f && written && !closed) reason = errno;
    if (!written || !closed) {
        fs::remove(temp, ec);
        fail(Error::Kind::OutputFailure, path + ": cannot write: " + std::strerror(reason ? reason : EIO));
    }
    move_into_place(temp, target);
}

void write_text_file(const std::string& path, const std::string& text) { write_file(path, text.data(), text.size()); }

}  // namespace fogmap
