#include "engine/ktx2.h"

#include <algorithm>
#include <cstring>
#include <iterator>
#include <map>
#include <stdexcept>

#include "core/error.h"
#include "engine/half.h"
#include "fogmap_version.h"

namespace fogmap {
namespace {
constexpr uint8_t kIdentifier[12] = {0xAB, 'K', 'T', 'X', ' ', '2', '0', 0xBB, '\r', '\n', 0x1A, '\n'};

struct Writer {
    std::vector<uint8_t>& out;
    void u32(uint32_t v) {
        for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
    }
    void u64(uint64_t v) {
        for (int i = 0; i < 8; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
    }
    void pad_to(size_t alignment) {
        while (out.size() % alignment) out.push_back(0);
    }
    void put_u32(size_t at, uint32_t v) {
        for (int i = 0; i < 4; ++i) out[at + i] = static_cast<uint8_t>(v >> (8 * i));
    }
    void put_u64(size_t at, uint64_t v) {
        for (int i = 0; i < 8; ++i) out[at + i] = static_cast<uint8_t>(v >> (8 * i));
    }
};

// The basic data format descriptor of a 4-channel float format, with its leading dfdTotalSize.
void write_dfd(Writer& w, KtxFormat format) {
    const uint32_t bits = format == KtxFormat::Rgba16f ? 16 : 32;
    const uint32_t samples = 4, block = 24 + 16 * samples;
    w.u32(4 + block);                   // dfdTotalSize
    w.u32(0);                           // vendorId 0 (Khronos), descriptorType 0 (basic)
    w.u32(2u | (block << 16));          // versionNumber 2, descriptorBlockSize
    w.u32(1u | (1u << 8) | (1u << 16)); // colorModel RGBSDA, colorPrimaries BT709, transferFunction LINEAR, flags 0
    w.u32(0);                           // texelBlockDimension 1x1x1x1
    w.u32(4 * bits / 8);                // bytesPlane0 (the texel), planes 1-3 none
    w.u32(0);                           // bytesPlane4-7
    const uint32_t channel[4] = {0, 1, 2, 15};  // R, G, B, A
    for (uint32_t s = 0; s < samples; ++s) {
        const uint32_t type = channel[s] | 0x80u | 0x40u;  // KHR_DF_SAMPLE_DATATYPE_FLOAT | SIGNED
        w.u32((s * bits) | ((bits - 1) << 16) | (type << 24));
        w.u32(0);            // samplePosition
        w.u32(0xBF800000u);  // sampleLower: -1.0f
        w.u32(0x3F800000u);  // sampleUpper: 1.0f
    }
}
}  // namespace

KtxFormat parse_ktx_format(const std::string& name) {
    if (name == "rgba16f") return KtxFormat::Rgba16f;
    if (name == "rgba32f") return KtxFormat::Rgba32f;
    throw_invalid("ktx_format: expected rgba16f or rgba32f, got '" + name + "'");
}

const char* to_string(KtxFormat format) { return format == KtxFormat::Rgba16f ? "rgba16f" : "rgba32f"; }
uint32_t vk_format(KtxFormat format) { return format == KtxFormat::Rgba16f ? 97u : 109u; }

Ktx2Bytes ktx2_cube(const std::vector<CubeLevel>& levels, KtxFormat format, const std::vector<std::pair<std::string, std::string>>& key_values) {
    if (levels.empty()) throw std::invalid_argument("ktx2_cube: no levels");
    for (size_t i = 0; i < levels.size(); ++i)
        if (levels[i].size != std::max(1, levels[0].size >> i) || levels[i].rgb.size() != static_cast<size_t>(kCubeFaces) * levels[i].size * levels[i].size * 3)
            throw std::invalid_argument("ktx2_cube: level " + std::to_string(i) + " is not half the size of the one before, or not 6 faces of RGB");
    Ktx2Bytes result;
    std::vector<uint8_t>& out = result.bytes;
    Writer w{out};
    const uint32_t texel = format == KtxFormat::Rgba16f ? 8 : 16;
    const uint32_t count = static_cast<uint32_t>(levels.size());
    out.assign(std::begin(kIdentifier), std::end(kIdentifier));
    w.u32(vk_format(format));
    w.u32(format == KtxFormat::Rgba16f ? 2 : 4);  // typeSize
    w.u32(static_cast<uint32_t>(levels[0].size));
    w.u32(static_cast<uint32_t>(levels[0].size));
    w.u32(0);      // pixelDepth: 2D
    w.u32(0);      // layerCount: not an array
    w.u32(6);      // faceCount: a cube
    w.u32(count);  // levelCount
    w.u32(0);      // supercompressionScheme: none
    const size_t index_at = out.size();
    for (int i = 0; i < 4; ++i) w.u32(0);  // dfd and kvd offsets and lengths, filled below
    w.u64(0);                              // sgdByteOffset
    w.u64(0);                              // sgdByteLength
    const size_t levels_at = out.size();
    out.resize(out.size() + 24 * static_cast<size_t>(count), 0);

    const size_t dfd_at = out.size();
    write_dfd(w, format);
    w.put_u32(index_at, static_cast<uint32_t>(dfd_at));
    w.put_u32(index_at + 4, static_cast<uint32_t>(out.size() - dfd_at));

    // Key/value data, sorted by key (the specification's order), each
    // entry padded to 4 bytes.
    std::map<std::string, std::string> kv(key_values.begin(), key_values.end());
    kv["KTXwriter"] = std::string("fogmap ") + FOGMAP_VERSION;
    const size_t kvd_at = out.size();
    for (const auto& [key, value] : kv) {
        w.u32(static_cast<uint32_t>(key.size() + 1 + value.size() + 1));
        out.insert(out.end(), key.begin(), key.end());
        out.push_back(0);
        out.insert(out.end(), value.begin(), value.end());
        out.push_back(0);
        w.pad_to(4);
    }
    w.put_u32(index_at + 8, static_cast<uint32_t>(kvd_at));
    w.put_u32(index_at + 12, static_cast<uint32_t>(out.size() - kvd_at));

    // Texels: the smallest level first, each level aligned to the texel size.
    for (int level = static_cast<int>(count) - 1; level >= 0; --level) {
        w.pad_to(texel);
        const CubeLevel& l = levels[level];
        const size_t at = out.size(), texels = static_cast<size_t>(kCubeFaces) * l.size * l.size;
        out.resize(at + texels * texel);
        uint8_t* p = out.data() + at;
        for (size_t t = 0; t < texels; ++t) {
            const float rgba[4] = {l.rgb[3 * t], l.rgb[3 * t + 1], l.rgb[3 * t + 2], 1.0f};
            if (format == KtxFormat::Rgba32f) {
                std::memcpy(p + 16 * t, rgba, 16);
            } else {
                for (int c = 0; c < 4; ++c) {
                    bool clamped = false;
                    const uint16_t h = float_to_half(rgba[c], &clamped);
                    result.clamped_half += clamped;
                    p[8 * t + 2 * c] = static_cast<uint8_t>(h);
                    p[8 * t + 2 * c + 1] = static_cast<uint8_t>(h >> 8);
                }
            }
        }
        const size_t entry = levels_at + 24 * static_cast<size_t>(level);
        w.put_u64(entry, at);
        w.put_u64(entry + 8, texels * texel);
        w.put_u64(entry + 16, texels * texel);
    }
    return result;
}

}  // namespace fogmap
