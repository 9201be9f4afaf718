// The thin I/O layer: OpenImageIO for files, OpenColorIO for colour.
// Everything else in fogmap sees plain float RGB buffers.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "core/image.h"

namespace fogmap {


struct ColorOptions {
    std::string colorspace;   // input colour space; empty = from metadata or bit depth
    std::string ocio_config;  // config file; empty = $OCIO, else the bundled one
};

struct ReadInfo {
    std::string colorspace;     // the colour space the pixels were converted from
    std::string colorspace_source;  // "option colorspace", "metadata" or "default for <type>"
    std::string config;         // the OCIO config used
    std::string format;         // file format name
    std::vector<std::string> warnings;
};

// Reads any image OpenImageIO can, as scene-linear float RGB (channels by
// name: R,G,B, else Y or a lone channel replicated; alpha is dropped, with a
// warning). Throws Error:
// UnreadableInput when the file cannot be opened or decoded, BadInput when
// it is a cube map, InvalidArgument for an unknown --colorspace.
// Refused before anything is allocated: a file that is not a regular file
// (UnreadableInput), more pixels than max_pixels or than memory can hold, a
// deep, multi-part or cropped (data window inside the display window) file,
// channels other than R,G,B or Y (BadInput).
constexpr size_t kDefaultMaxPixels = size_t{16384} * 8192;
Image read_image(const std::string& path, const ColorOptions& color, ReadInfo& info, size_t max_pixels = kDefaultMaxPixels);
// Bytes of memory the system can give now (MemAvailable), 0 if unknown:
// what a header's claim is checked against before anything is allocated.
size_t available_memory();

// The checks read_image makes before decoding a pixel (the file, its header,
// its size against the header), for a batch to refuse a bad input before it
// writes anything. Throws as read_image does.
void check_image(const std::string& path, size_t max_pixels = kDefaultMaxPixels);

struct Metadata {
    std::vector<std::pair<std::string, std::string>> strings;
    std::vector<std::pair<std::string, float>> floats;
    std::vector<std::pair<std::string, int>> ints;
};

// The standard envmap attribute an EXR carries: none for images that are
// not one map of the sphere, else latlong or cube (ImfEnvmap.h).
enum class Envmap { None, LatLong, Cube };

struct WriteOptions {
    bool half = false;              // 16-bit half float (values beyond 65504 clamp to it)
    std::string compression = "piz";
    Envmap envmap = Envmap::LatLong;
};

// Writes an EXR with options.envmap's attribute (a lat-long map unless
// told otherwise), atomically: to
// a temporary file beside the target, renamed into place when complete.
// Returns the number of values clamped to the half range. Throws
// Error(OutputFailure) naming the file.
size_t write_exr(const std::string& path, const Image& image, const Metadata& metadata, const WriteOptions& options);

// Writes a tiled, mip-mapped EXR (MIPMAP_LEVELS, ROUND_DOWN, tile x tile
// tiles): `levels` holds every level OpenEXR's level rule gives level 0's
// size, largest first, as write_exr does otherwise.
size_t write_exr_mip_levels(const std::string& path, const std::vector<Image>& levels, const Metadata& metadata, const WriteOptions& options, int tile);

// Writes a float EXR of `channels` channels named prefix00, prefix01, ...
// (values interleaved, row-major), atomically and losslessly: a table, not
// a lat-long map.
void write_exr_channels(const std::string& path, int width, int height, int channels, const std::vector<float>& values, const std::string& prefix,
                        const Metadata& metadata);

// Writes bytes (or text) to `path` atomically: a temporary file beside it,
// every write and the close checked, flushed to disk, renamed into place.
// Throws Error(OutputFailure) naming the file and the OS reason.
void write_file(const std::string& path, const void* data, size_t size);
void write_text_file(const std::string& path, const std::string& text);

// fogmap's data folder (the OCIO config, the sample map city.exr): $FOGMAP_DATA,
// else PREFIX/share/fogmap beside the executable's bin/ (or share/fogmap in the
// build folder), else the configured install prefix's. "" if none has it.
std::string data_dir();
// data_dir()/ocio/config.ocio, or "".
std::string bundled_ocio_config();

}  // namespace fogmap
