#include "engine/cube_exr.h"

#include <OpenEXR/ImfEnvmap.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fogmap {

OpenExrCubeLayout openexr_cube_layout(int size) {
    const Imath::Box2i window(Imath::V2i(0, 0), Imath::V2i(size - 1, 6 * size - 1));
    const size_t texels = static_cast<size_t>(kCubeFaces) * size * size;
    OpenExrCubeLayout layout;
    layout.gl_texel.assign(texels, 0);
    layout.direction.assign(texels, Vec3{});
    // Imf::CubeMap maps face positions 0 .. N - 1 to -1 .. 1; the cell
    // centre of texel i, (i + 1/2) / N on the unit face, is position
    // (i + 1/2)(N - 1)/N there.
    const float centre = size > 1 ? static_cast<float>(size - 1) / size : 0.0f;
    for (int f = 0; f < kCubeFaces; ++f) {
        const auto face = static_cast<Imf::CubeMapFace>(f);
        for (int j = 0; j < size; ++j)
            for (int i = 0; i < size; ++i) {
                const Imath::V2f at = Imf::CubeMap::pixelPosition(face, window, Imath::V2f(static_cast<float>(i), static_cast<float>(j)));
                const Imath::V3f d = Imf::CubeMap::direction(face, window, Imath::V2f((i + 0.5f) * centre, (j + 0.5f) * centre));
                Vec3 dir{d.x, d.y, d.z};
                const double n = std::sqrt(dot(dir, dir));
                dir = {dir.x / n, dir.y / n, dir.z / n};
                int gl_face = 0;
                double sc = 0, tc = 0;
                cube_face_of(dir, gl_face, sc, tc);
                const int gi = std::clamp(static_cast<int>(std::lround((sc + 1.0) * 0.5 * size - 0.5)), 0, size - 1);
                const int gj = std::clamp(static_cast<int>(std::lround((tc + 1.0) * 0.5 * size - 0.5)), 0, size - 1);
                const size_t pixel = static_cast<size_t>(std::lround(at.y)) * size + static_cast<size_t>(std::lround(at.x));
                layout.gl_texel[pixel] = (static_cast<size_t>(gl_face) * size + gj) * size + gi;
                layout.direction[pixel] = dir;
            }
    }
    return layout;
}

Image openexr_cube_image(const CubeLevel& level) {
    const OpenExrCubeLayout layout = openexr_cube_layout(level.size);
    Image image{level.size, 6 * level.size, PixelBuffer(level.rgb.size(), 0.0f)};
    for (size_t p = 0; p < layout.gl_texel.size(); ++p)
        for (int c = 0; c < 3; ++c) image.rgb[3 * p + c] = level.rgb[3 * layout.gl_texel[p] + c];
    return image;
}

namespace {
// The next smaller face: each texel the solid-angle-weighted mean of the 2 x 2 above it.
CubeLevel halve(const CubeLevel& level) {
    const int n = level.size, h = n / 2;
    CubeLevel next{h, std::vector<float>(static_cast<size_t>(kCubeFaces) * h * h * 3, 0.0f)};
    for (int f = 0; f < kCubeFaces; ++f)
        for (int j = 0; j < h; ++j)
            for (int i = 0; i < h; ++i) {
                double sum[3] = {0, 0, 0}, weight = 0;
                for (int dj = 0; dj < 2; ++dj)
                    for (int di = 0; di < 2; ++di) {
                        const double w = cube_texel_solid_angle(2 * i + di, 2 * j + dj, n);
                        const size_t t = (static_cast<size_t>(f) * n + 2 * j + dj) * n + 2 * i + di;
                        for (int c = 0; c < 3; ++c) sum[c] += w * level.rgb[3 * t + c];
                        weight += w;
                    }
                const size_t t = (static_cast<size_t>(f) * h + j) * h + i;
                for (int c = 0; c < 3; ++c) next.rgb[3 * t + c] = static_cast<float>(sum[c] / weight);
            }
    return next;
}
}  // namespace

std::vector<Image> openexr_cube_mip_levels(const std::vector<CubeLevel>& chain) {
    if (chain.empty()) throw std::invalid_argument("openexr_cube_mip_levels: no levels");
    std::vector<Image> levels;
    CubeLevel last;
    for (size_t i = 0; i < chain.size(); ++i) {
        if (chain[i].size != std::max(1, chain[0].size >> i)) throw std::invalid_argument("openexr_cube_mip_levels: a level is not half the one before");
        levels.push_back(openexr_cube_image(chain[i]));
    }
    last = chain.back();
    while (last.size > 1) {
        last = halve(last);
        levels.push_back(openexr_cube_image(last));
    }
    // One texel a face: the 1 x 6 image's rows (each face a sixth of the
    // sphere) averaged as OpenEXR's rounded-down levels shrink, 1 x 3 then 1 x 1.
    while (levels.back().height > 1) {
        const Image& above = levels.back();
        const int rows = above.height / 2;
        Image next{1, rows, PixelBuffer(static_cast<size_t>(rows) * 3, 0.0f)};
        for (int r = 0; r < rows; ++r) {
            const int first = r * above.height / rows, end = (r + 1) * above.height / rows;
            for (int c = 0; c < 3; ++c) {
                double sum = 0;
                for (int k = first; k < end; ++k) sum += above.rgb[3 * k + c];
                next.rgb[3 * r + c] = static_cast<float>(sum / (end - first));
            }
        }
        levels.push_back(std::move(next));
    }
    return levels;
}

}  // namespace fogmap
