#include "io/brdf_io.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "core/error.h"
#include "io/image_io.h"

namespace fs = std::filesystem;

namespace fogmap {
namespace {

constexpr int32_t kDims[3] = {TabulatedBrdf::kThetaH, TabulatedBrdf::kThetaD, TabulatedBrdf::kPhiD};
constexpr int kExrWidth = TabulatedBrdf::kPhiD, kExrHeight = TabulatedBrdf::kThetaH * TabulatedBrdf::kThetaD;

std::string extension(const std::string& path) {
    std::string e = fs::path(path).extension().string();
    for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

}  // namespace

TabulatedBrdf read_merl(const std::string& path) {
    if (!fs::is_regular_file(path)) throw Error(Error::Kind::UnreadableInput, path + ": no such file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(Error::Kind::UnreadableInput, path + ": cannot open");
    const auto size = fs::file_size(path);
    const auto expected = sizeof kDims + 3 * TabulatedBrdf::kBins * sizeof(double);
    int32_t dims[3] = {0, 0, 0};
    in.read(reinterpret_cast<char*>(dims), sizeof dims);
    if (!in || dims[0] != kDims[0] || dims[1] != kDims[1] || dims[2] != kDims[2])
        throw Error(Error::Kind::BadInput, path + ": not a MERL BRDF (its header gives " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" +
                                               std::to_string(dims[2]) + ", expected 90x90x180)");
    if (size != expected)
        throw Error(Error::Kind::BadInput, path + ": " + std::to_string(size) + " bytes, a MERL BRDF has " + std::to_string(expected));
    TabulatedBrdf b;
    for (int c = 0; c < 3; ++c) {
        in.read(reinterpret_cast<char*>(b.raw[c].data()), static_cast<std::streamsize>(TabulatedBrdf::kBins * sizeof(double)));
        if (!in) throw Error(Error::Kind::UnreadableInput, path + ": cannot read its tables");
    }
    // MERL marks bins it did not measure with negative values (-1): no
    // light there, as MERL's own reader and others treat them.
    for (auto& channel : b.raw) {
        size_t marked = 0;
        for (double& v : channel)
            if (v < 0 && std::isfinite(v)) v = 0, ++marked;
        b.unmeasured_bins = std::max(b.unmeasured_bins, marked);
    }
    validate_brdf(b, path);
    return b;
}

void write_merl(const std::string& path, const TabulatedBrdf& brdf) {
    validate_brdf(brdf, path);
    std::vector<char> bytes(sizeof kDims + 3 * TabulatedBrdf::kBins * sizeof(double));
    std::memcpy(bytes.data(), kDims, sizeof kDims);
    for (int c = 0; c < 3; ++c)
        std::memcpy(bytes.data() + sizeof kDims + c * TabulatedBrdf::kBins * sizeof(double), brdf.raw[c].data(), TabulatedBrdf::kBins * sizeof(double));
    write_file(path, bytes.data(), bytes.size());
}

namespace {

TabulatedBrdf read_brdf_exr(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw Error(Error::Kind::UnreadableInput, path + ": cannot read: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.width != kExrWidth || spec.height != kExrHeight || spec.nchannels < 3)
        throw Error(Error::Kind::BadInput, path + ": " + std::to_string(spec.width) + "x" + std::to_string(spec.height) + "x" + std::to_string(spec.nchannels) +
                                               "; a fogmap BRDF EXR is 180x8100 RGB (docs/design.md section 12)");
    std::vector<float> px(static_cast<size_t>(kExrWidth) * kExrHeight * 3);
    if (!in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, px.data())) throw Error(Error::Kind::UnreadableInput, path + ": cannot decode: " + in->geterror());
    TabulatedBrdf b;
    for (size_t i = 0; i < TabulatedBrdf::kBins; ++i)
        for (int c = 0; c < 3; ++c) b.raw[c][i] = px[3 * i + c] / TabulatedBrdf::kScale[c];
    validate_brdf(b, path);
    return b;
}

void write_brdf_exr(const std::string& path, const TabulatedBrdf& brdf) {
    Image table;
    table.width = kExrWidth, table.height = kExrHeight;
    table.rgb.resize(TabulatedBrdf::kBins * 3);
    for (size_t i = 0; i < TabulatedBrdf::kBins; ++i)
        for (int c = 0; c < 3; ++c) table.rgb[3 * i + c] = static_cast<float>(brdf.raw[c][i] * TabulatedBrdf::kScale[c]);
    Metadata m;
    m.strings.emplace_back("fogmap:brdf", "merl-grid");
    WriteOptions w;
    w.compression = "zip";
    w.envmap = Envmap::None;
    write_exr(path, table, m, w);  // OpenEXR itself: no capture date, the same bytes each run
}

}  // namespace

void write_slices_exr(const std::string& path, const Image& stacked, int theta_o_count, double tsp) {
    // Through OpenEXR itself (image_io), so the file holds no capture date:
    // identical runs write identical bytes.
    Metadata m;
    m.ints.emplace_back("fogmap:theta_o_count", theta_o_count);
    m.floats.emplace_back("fogmap:tsp", static_cast<float>(tsp));
    m.strings.emplace_back("fogmap:slices", tsp > 0 ? "S_eff = S conv PSF(Tsp): cosine-weighted BRDF slices convolved (docs/design.md section 12)"
                                                    : "S = f cos(theta_i): cosine-weighted BRDF slices (docs/design.md section 12)");
    WriteOptions w;
    w.compression = "zip";
    w.envmap = Envmap::None;  // a stack of slices, not one map of the sphere
    write_exr(path, stacked, m, w);
}

Image read_slices_exr(const std::string& path, int& theta_o_count, double& tsp) {
    if (!fs::is_regular_file(path)) throw Error(Error::Kind::UnreadableInput, path + ": no such file");
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw Error(Error::Kind::UnreadableInput, path + ": cannot read: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    theta_o_count = spec.get_int_attribute("fogmap:theta_o_count", 0);
    tsp = spec.get_float_attribute("fogmap:tsp", -1.0f);
    if (theta_o_count < 2 || tsp < 0 || spec.nchannels < 3)
        throw Error(Error::Kind::BadInput, path + ": not BRDF slices written by fogmap brdf (no fogmap:theta_o_count / fogmap:tsp)");
    Image img;
    img.width = spec.width, img.height = spec.height;
    img.rgb.resize(img.pixels() * 3);
    if (!in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, img.rgb.data())) throw Error(Error::Kind::UnreadableInput, path + ": cannot decode: " + in->geterror());
    for (float v : img.rgb)
        if (!std::isfinite(v)) throw Error(Error::Kind::BadInput, path + ": non-finite values");
    return img;
}

TabulatedBrdf read_brdf(const std::string& path) {
    const std::string e = extension(path);
    if (e == ".binary") return read_merl(path);
    if (e == ".exr") {
        if (!fs::is_regular_file(path)) throw Error(Error::Kind::UnreadableInput, path + ": no such file");
        return read_brdf_exr(path);
    }
    throw Error(Error::Kind::InvalidArgument, path + ": a BRDF is a MERL .binary or a fogmap .exr");
}

void write_brdf(const std::string& path, const TabulatedBrdf& brdf) {
    const std::string e = extension(path);
    if (e == ".binary") return write_merl(path, brdf);
    if (e == ".exr") {
        validate_brdf(brdf, path);
        return write_brdf_exr(path, brdf);
    }
    throw Error(Error::Kind::InvalidArgument, path + ": write a BRDF as .binary (MERL) or .exr");
}

}  // namespace fogmap
