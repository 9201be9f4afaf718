#include "io/image_io.h"

#include <OpenColorIO/OpenColorIO.h>
#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "core/error.h"

namespace OCIO = OCIO_NAMESPACE;
namespace fs = std::filesystem;

namespace fogmap {
namespace {

[[noreturn]] void fail(Error::Kind kind, const std::string& message) { throw Error(kind, message); }

std::string executable_dir() {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    return ec ? std::string() : exe.parent_path().string();
}

OCIO::ConstConfigRcPtr load_config(const ColorOptions& color, std::string& used) {
    std::string path = color.ocio_config;
    if (path.empty()) {
        const char* env = std::getenv("OCIO");
        path = (env && *env) ? env : bundled_ocio_config();
    }
    if (path.empty()) fail(Error::Kind::InvalidArgument, "no OCIO config: set $OCIO or pass --ocio-config FILE");
    try {
        used = path;
        return OCIO::Config::CreateFromFile(path.c_str());
    } catch (const OCIO::Exception& e) {
        fail(Error::Kind::InvalidArgument, "--ocio-config " + path + ": " + e.what());
    }
}

bool is_cube_map(const OIIO::ImageSpec& spec) {
    if (spec.get_int_attribute("envmap", -1) == 1 || spec.get_int_attribute("openexr:envmap", -1) == 1) return true;
    const std::string format = spec.get_string_attribute("textureformat");
    return format.find("CubeFace") != std::string::npos;
}

}  // namespace

std::string bundled_ocio_config() {
    const std::string dir = executable_dir();
    for (const std::string& candidate : {dir + "/../share/fogmap/ocio/config.ocio", std::string(FOGMAP_SOURCE_DATA_DIR) + "/ocio/config.ocio"})
        if (!dir.empty() && fs::exists(candidate)) return fs::weakly_canonical(candidate).string();
    return fs::exists(std::string(FOGMAP_SOURCE_DATA_DIR) + "/ocio/config.ocio") ? std::string(FOGMAP_SOURCE_DATA_DIR) + "/ocio/config.ocio" : "";
}

Image read_image(const std::string& path, const ColorOptions& color, ReadInfo& info) {
    std::error_code ec;
    if (!fs::exists(path, ec)) fail(Error::Kind::UnreadableInput, path + ": no such file");
    if (fs::is_directory(path, ec)) fail(Error::Kind::UnreadableInput, path + ": is a directory, not an image");
    auto in = OIIO::ImageInput::open(path);
    if (!in) fail(Error::Kind::UnreadableInput, path + ": cannot read: " + OIIO::geterror());
    const OIIO::ImageSpec spec = in->spec();
    info.format = in->format_name();
    if (is_cube_map(spec)) fail(Error::Kind::BadInput, path + ": is a cube map; fogmap needs a lat-long (2:1) environment map");
    if (spec.width < 1 || spec.height < 1 || spec.nchannels < 1) fail(Error::Kind::BadInput, path + ": empty image");
    if (spec.width != 2 * spec.height)
        fail(Error::Kind::BadInput, path + ": is " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                                        "; a lat-long environment map must be twice as wide as it is high");
    const int channels = std::min(spec.nchannels, 3);
    std::vector<float> raw(static_cast<size_t>(spec.width) * spec.height * channels);
    if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, raw.data()))
        fail(Error::Kind::UnreadableInput, path + ": cannot decode: " + in->geterror());
    in->close();

    Image image;
    image.width = spec.width;
    image.height = spec.height;
    image.rgb.resize(image.pixels() * 3);
    for (size_t p = 0; p < image.pixels(); ++p)
        for (int c = 0; c < 3; ++c) image.rgb[3 * p + c] = raw[p * channels + std::min(c, channels - 1)];

    // Colour: --colorspace, else the file's own, else by bit depth.
    OCIO::ConstConfigRcPtr config = load_config(color, info.config);
    const bool is_float = spec.format.basetype == OIIO::TypeDesc::FLOAT || spec.format.basetype == OIIO::TypeDesc::HALF ||
                          spec.format.basetype == OIIO::TypeDesc::DOUBLE;
    std::string source = color.colorspace;
    info.colorspace_source = "--colorspace";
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
        fail(Error::Kind::InvalidArgument, "--colorspace: '" + source + "' is not in the OCIO config " + info.config);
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

size_t write_exr(const std::string& path, const Image& image, const Metadata& metadata, const WriteOptions& options) {
    const fs::path target(path);
    const fs::path temp = target.parent_path() / ("." + target.stem().string() + ".tmp-" + std::to_string(getpid()) + ".exr");
    OIIO::ImageSpec spec(image.width, image.height, 3, options.half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"R", "G", "B"};
    spec.attribute("compression", options.compression);
    spec.attribute("envmap", 0);  // OpenEXR's Envmap attribute: 0 = ENVMAP_LATLONG
    for (const auto& [k, v] : metadata.strings) spec.attribute(k, v);
    for (const auto& [k, v] : metadata.floats) spec.attribute(k, v);
    for (const auto& [k, v] : metadata.ints) spec.attribute(k, v);

    // Half: clamp to its largest finite value rather than write Inf.
    size_t clamped = 0;
    const std::vector<float>* pixels = &image.rgb;
    std::vector<float> limited;
    if (options.half) {
        limited = image.rgb;
        for (float& v : limited)
            if (v > 65504.0f) v = 65504.0f, ++clamped;
            else if (v < -65504.0f) v = -65504.0f, ++clamped;
        pixels = &limited;
    }
    auto out = OIIO::ImageOutput::create(temp.string());
    if (!out) fail(Error::Kind::OutputFailure, path + ": cannot create an EXR writer: " + OIIO::geterror());
    const bool ok = out->open(temp.string(), spec) && out->write_image(OIIO::TypeDesc::FLOAT, pixels->data()) && out->close();
    std::error_code ec;
    if (!ok) {
        const std::string why = out->geterror();
        out.reset();
        fs::remove(temp, ec);
        fail(Error::Kind::OutputFailure, path + ": cannot write: " + why);
    }
    out.reset();
    fs::rename(temp, target, ec);
    if (ec) {
        fs::remove(temp, ec);
        fail(Error::Kind::OutputFailure, path + ": cannot move into place: " + ec.message());
    }
    return clamped;
}

}  // namespace fogmap
