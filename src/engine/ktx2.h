// KTX 2.0 (Khronos, https://registry.khronos.org/KTX/specs/2.0/ktxspec.v2.html)
// cube maps with every mip level, uncompressed RGBA16F or RGBA32F, and 2D
// RG tables, written (and read back, for fogview) by fogmap itself (no KTX2 library is packaged for Debian 12; the tests
// read the files back with an independent reader, ktx-parse).
//
// Layout: the 80-byte header, the level index (level 0 first), a basic
// data format descriptor (RGBSDA, BT.709 primaries, linear), the key/value
// data sorted by key, then the levels' texels from the smallest level to
// the largest, each level face by face (+X, -X, +Y, -Y, +Z, -Z), each face
// row by row from t = 0 (engine/cube.h), alpha 1.
#pragma once
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "engine/cube.h"

namespace fogmap {

enum class KtxFormat { Rgba16f, Rgba32f };
KtxFormat parse_ktx_format(const std::string& name);  // "rgba16f" | "rgba32f"
const char* to_string(KtxFormat format);
// VK_FORMAT_R16G16B16A16_SFLOAT = 97, R32G32B32A32_SFLOAT = 109; with 2
// channels R16G16_SFLOAT = 83, R32G32_SFLOAT = 103 (the format's precision
// is kept, its channel count follows the data).
uint32_t vk_format(KtxFormat format, int channels = 4);

struct Ktx2Bytes {
    std::vector<uint8_t> bytes;
    size_t clamped_half = 0;  // finite values beyond 65504 written as 65504 (RGBA16F)
};

// `levels`: level 0 first, each half the size of the one before.
// `key_values`: written as UTF-8 strings (NUL-terminated), with KTXwriter.
Ktx2Bytes ktx2_cube(const std::vector<CubeLevel>& levels, KtxFormat format, const std::vector<std::pair<std::string, std::string>>& key_values);

// A 2D size x size table of two channels (the DFG table), one level:
// R16G16_SFLOAT or R32G32_SFLOAT, rows from t = 0, `rg` interleaved.
Ktx2Bytes ktx2_rg_table(int size, const std::vector<float>& rg, KtxFormat format, const std::vector<std::pair<std::string, std::string>>& key_values);

// What read_ktx2 returns: the texels as float, `channels` per texel as
// stored (4 for RGBA, 2 for RG), level 0 first, each level face-major.
struct Ktx2Texture {
    int size = 0, faces = 1, channels = 4;
    uint32_t vk_format = 0;
    std::vector<std::vector<float>> levels;
    std::vector<std::pair<std::string, std::string>> key_values;
    std::string value(const std::string& key) const;  // "" when absent
};

// Reads a KTX2 file of the kinds fogmap writes (square 2D or cube,
// uncompressed R16G16[B16A16]_SFLOAT or R32G32[B32A32]_SFLOAT, no
// supercompression). Throws Error(BadInput) naming `name`.
Ktx2Texture read_ktx2(const std::vector<uint8_t>& bytes, const std::string& name);

}  // namespace fogmap
