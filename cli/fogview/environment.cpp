#include "environment.h"

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <regex>

#include "core/error.h"
#include "pipeline/convolve.h"

namespace fs = std::filesystem;
using fogmap::Error;
using fogmap::Image;

namespace fogview {
namespace {

Image read_exr(const fs::path& path, float* tsv = nullptr, std::string* psf = nullptr) {
    if (!fs::exists(path)) throw Error(Error::Kind::UnreadableInput, path.string() + ": no such file (is this a fogmap output folder?)");
    auto in = OIIO::ImageInput::open(path.string());
    if (!in) throw Error(Error::Kind::UnreadableInput, path.string() + ": cannot read: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.nchannels < 3 || spec.width != 2 * spec.height)
        throw Error(Error::Kind::BadInput, path.string() + ": not a 2:1 RGB lat-long map");
    Image image;
    image.width = spec.width;
    image.height = spec.height;
    image.rgb.resize(image.pixels() * 3);
    if (!in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, image.rgb.data()))
        throw Error(Error::Kind::UnreadableInput, path.string() + ": cannot decode: " + in->geterror());
    if (tsv) *tsv = spec.get_float_attribute("fogmap:tsv", -1.0f);
    if (psf) *psf = spec.get_string_attribute("fogmap:psf", "exact");
    return image;
}

}  // namespace

EnvironmentMaps load_output_folder(const std::string& dir_name) {
    const fs::path dir(dir_name);
    if (!fs::is_directory(dir)) throw Error(Error::Kind::UnreadableInput, dir_name + ": not a folder");
    EnvironmentMaps m;
    float tsv = -1.0f;
    m.fogged = read_exr(dir / "fogged.exr", &tsv, &m.psf);
    if (tsv < 0.0f) throw Error(Error::Kind::BadInput, (dir / "fogged.exr").string() + ": has no fogmap:tsv (not written by fogmap convolve?)");
    m.exact_tsv = tsv;
    m.irradiance = read_exr(dir / "irradiance.exr");

    // Specular maps: the exponents closest to 16, 64, 256 and 1024.
    std::vector<double> found;
    const std::regex pattern("specular_s([0-9.]+)\\.exr");
    for (const auto& entry : fs::directory_iterator(dir)) {
        std::smatch match;
        const std::string name = entry.path().filename().string();
        if (!std::regex_match(name, match, pattern)) continue;
        char* end = nullptr;
        const double s = std::strtod(match[1].str().c_str(), &end);
        if (*end == '\0' && s >= 0.0 && fogmap::specular_name(s) + ".exr" == name) found.push_back(s);  // else not one of fogmap's: skipped

    }
    std::sort(found.begin(), found.end());
    for (double target : {16.0, 64.0, 256.0, 1024.0}) {
        double best = -1;
        for (double s : found)
            if ((best < 0 || std::abs(std::log(s + 1) - std::log(target + 1)) < std::abs(std::log(best + 1) - std::log(target + 1))) &&
                std::find(m.exponents.begin(), m.exponents.end(), s) == m.exponents.end())
                best = s;
        if (best >= 0) m.exponents.push_back(best);
    }
    std::sort(m.exponents.begin(), m.exponents.end());
    for (double s : m.exponents) m.specular.push_back(read_exr(dir / (fogmap::specular_name(s) + ".exr")));

    const fs::path basis = dir / "basis";
    m.has_basis = fs::exists(basis / "L.exr") && fs::exists(basis / "npsf.exr") && fs::exists(basis / "irradiance_L.exr") &&
                  fs::exists(basis / "irradiance_npsf.exr");
    for (double s : m.exponents)
        m.has_basis = m.has_basis && fs::exists(basis / (fogmap::specular_name(s) + "_L.exr")) && fs::exists(basis / (fogmap::specular_name(s) + "_npsf.exr"));
    if (!m.has_basis && fs::is_directory(basis))
        std::fprintf(stderr, "fogview: warning: %s is incomplete; showing the exact maps only (no live Tsv, no clear-day view)\n", basis.c_str());
    if (m.exponents.empty())
        std::fprintf(stderr, "fogview: warning: %s has no specular_s*.exr maps; only the diffuse sphere is drawn\n", dir.c_str());

    if (m.has_basis) {
        m.L = read_exr(basis / "L.exr");
        m.npsf = read_exr(basis / "npsf.exr");
        m.irradiance_L = read_exr(basis / "irradiance_L.exr");
        m.irradiance_npsf = read_exr(basis / "irradiance_npsf.exr");
        for (double s : m.exponents) {
            m.specular_L.push_back(read_exr(basis / (fogmap::specular_name(s) + "_L.exr")));
            m.specular_npsf.push_back(read_exr(basis / (fogmap::specular_name(s) + "_npsf.exr")));
        }
    }
    return m;
}

EnvironmentMaps convolve_and_load(const std::string& input, double tsv, const std::string& work_dir, bool progress) {
    fogmap::ConvolveOptions o;
    o.input = input;
    o.output_dir = work_dir;
    o.tsv = tsv;
    o.outputs = {"fogged", "irradiance", "specular", "basis"};
    o.phong = {16, 64, 256, 1024};
    if (progress)
        o.progress = [](const std::string& stage, double f) {
            std::fprintf(stderr, "\rfogview: convolving: %-10s %3d%%", stage.c_str(), static_cast<int>(std::lround(100 * f)));
            if (stage == "done") std::fputc('\n', stderr);
        };
    // A viewer shows the map: NaN/Inf pixels are repaired from their
    // neighbours (fogmap convolve refuses them unless --fix-nonfinite).
    o.nonfinite = fogmap::NonFinitePolicy::Neighbors;
    const fogmap::ConvolveResult result = fogmap::run_convolve(o);
    for (const std::string& w : result.warnings) std::fprintf(stderr, "fogview: warning: %s\n", w.c_str());
    return load_output_folder(work_dir);
}

void mean_radiance(const Image& image, float rgb[3]) {
    double sum[3] = {0, 0, 0}, weight = 0;
    for (int y = 0; y < image.height; ++y) {
        const double w = std::sin(std::numbers::pi * (y + 0.5) / image.height);
        for (int x = 0; x < image.width; ++x)
            for (int c = 0; c < 3; ++c) sum[c] += w * image.rgb[3 * (static_cast<size_t>(y) * image.width + x) + c];
        weight += w * image.width;
    }
    for (int c = 0; c < 3; ++c) rgb[c] = static_cast<float>(sum[c] / weight);
}

void sample_latlong(const Image& image, const double d[3], double rgb[3]) {
    const double pi = std::numbers::pi;
    const double u = (pi - std::atan2(d[0], d[2])) / (2 * pi), v = (0.5 * pi - std::asin(std::clamp(d[1], -1.0, 1.0))) / pi;
    // GL_LINEAR with repeat in u, clamp-to-edge in v.
    const double fx = u * image.width - 0.5, fy = std::clamp(v * image.height - 0.5, 0.0, image.height - 1.0);
    const int x0 = static_cast<int>(std::floor(fx)), y0 = std::min(static_cast<int>(fy), image.height - 1);
    const int y1 = std::min(y0 + 1, image.height - 1);
    const double ax = fx - x0, ay = fy - y0;
    auto at = [&](int x, int y, int c) {
        x = ((x % image.width) + image.width) % image.width;
        return static_cast<double>(image.rgb[3 * (static_cast<size_t>(y) * image.width + x) + c]);
    };
    for (int c = 0; c < 3; ++c)
        rgb[c] = (1 - ay) * ((1 - ax) * at(x0, y0, c) + ax * at(x0 + 1, y0, c)) + ay * ((1 - ax) * at(x0, y1, c) + ax * at(x0 + 1, y1, c));
}

}  // namespace fogview
