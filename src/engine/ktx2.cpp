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

// The basic data format descriptor of a float format of `samples` channels
// (RG or RGBA), with its leading dfdTotalSize.
void write_dfd(Writer& w, KtxFormat format, uint32_t samples) {
    const uint32_t bits = format == KtxFormat::Rgba16f ? 16 : 32;
    const uint32_t block = 24 + 16 * samples;
    w.u32(4 + block);                   // dfdTotalSize
    w.u32(0);                           // vendorId 0 (Khronos), descriptorType 0 (basic)
    w.u32(2u | (block << 16));          // versionNumber 2, descriptorBlockSize
    w.u32(1u | (1u << 8) | (1u << 16)); // colorModel RGBSDA, colorPrimaries BT709, transferFunction LINEAR, flags 0
    w.u32(0);                           // texelBlockDimension 1x1x1x1
    w.u32(samples * bits / 8);          // bytesPlane0 (the texel), planes 1-3 none
    w.u32(0);                           // bytesPlane4-7
    const uint32_t channel[4] = {0, 1, 2, 15};  // R, G, B, A (RG: R, G)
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
uint32_t vk_format(KtxFormat format, int channels) {
    if (channels == 2) return format == KtxFormat::Rgba16f ? 83u : 103u;
    return format == KtxFormat::Rgba16f ? 97u : 109u;
}

namespace {
// Any texture fogmap writes: `faces` (1 or 6) faces of size x size texels
// at each level, `channels` (2 or 4) of them stored per texel from the
// `source` channels given (RGB cubes gain alpha 1).
struct Texture {
    int size = 0, faces = 1, channels = 4, source = 3;
    std::vector<const std::vector<float>*> levels;  // level 0 first
};

Ktx2Bytes ktx2_texture(const Texture& t, KtxFormat format, const std::vector<std::pair<std::string, std::string>>& key_values) {
    Ktx2Bytes result;
    std::vector<uint8_t>& out = result.bytes;
    Writer w{out};
    const uint32_t component = format == KtxFormat::Rgba16f ? 2 : 4, texel = component * t.channels;
    const uint32_t count = static_cast<uint32_t>(t.levels.size());
    out.assign(std::begin(kIdentifier), std::end(kIdentifier));
    w.u32(vk_format(format, t.channels));
    w.u32(component);  // typeSize
    w.u32(static_cast<uint32_t>(t.size));
    w.u32(static_cast<uint32_t>(t.size));
    w.u32(0);                                   // pixelDepth: 2D
    w.u32(0);                                   // layerCount: not an array
    w.u32(static_cast<uint32_t>(t.faces));      // faceCount: 6 for a cube
    w.u32(count);                               // levelCount
    w.u32(0);                                   // supercompressionScheme: none
    const size_t index_at = out.size();
    for (int i = 0; i < 4; ++i) w.u32(0);  // dfd and kvd offsets and lengths, filled below
    w.u64(0);                              // sgdByteOffset
    w.u64(0);                              // sgdByteLength
    const size_t levels_at = out.size();
    out.resize(out.size() + 24 * static_cast<size_t>(count), 0);

    const size_t dfd_at = out.size();
    write_dfd(w, format, static_cast<uint32_t>(t.channels));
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
        const std::vector<float>& values = *t.levels[level];
        const int size = std::max(1, t.size >> level);
        const size_t at = out.size(), texels = static_cast<size_t>(t.faces) * size * size;
        out.resize(at + texels * texel);
        uint8_t* p = out.data() + at;
        for (size_t i = 0; i < texels; ++i) {
            float v[4] = {0.0f, 0.0f, 0.0f, 1.0f};
            for (int c = 0; c < std::min(t.source, t.channels); ++c) v[c] = values[t.source * i + c];
            if (format == KtxFormat::Rgba32f) {
                std::memcpy(p + texel * i, v, texel);
            } else {
                for (int c = 0; c < t.channels; ++c) {
                    bool clamped = false;
                    const uint16_t h = float_to_half(v[c], &clamped);
                    result.clamped_half += clamped;
                    p[texel * i + 2 * c] = static_cast<uint8_t>(h);
                    p[texel * i + 2 * c + 1] = static_cast<uint8_t>(h >> 8);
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
}  // namespace

Ktx2Bytes ktx2_cube(const std::vector<CubeLevel>& levels, KtxFormat format, const std::vector<std::pair<std::string, std::string>>& key_values) {
    if (levels.empty()) throw std::invalid_argument("ktx2_cube: no levels");
    Texture t{levels[0].size, kCubeFaces, 4, 3, {}};
    for (size_t i = 0; i < levels.size(); ++i) {
        if (levels[i].size != std::max(1, levels[0].size >> i) || levels[i].rgb.size() != static_cast<size_t>(kCubeFaces) * levels[i].size * levels[i].size * 3)
            throw std::invalid_argument("ktx2_cube: level " + std::to_string(i) + " is not half the size of the one before, or not 6 faces of RGB");
        t.levels.push_back(&levels[i].rgb);
    }
    return ktx2_texture(t, format, key_values);
}

Ktx2Bytes ktx2_rg_table(int size, const std::vector<float>& rg, KtxFormat format, const std::vector<std::pair<std::string, std::string>>& key_values) {
    if (size < 1 || rg.size() != static_cast<size_t>(size) * size * 2) throw std::invalid_argument("ktx2_rg_table: not size x size RG values");
    return ktx2_texture(Texture{size, 1, 2, 2, {&rg}}, format, key_values);
}

std::string Ktx2Texture::value(const std::string& key) const {
    for (const auto& [k, v] : key_values)
        if (k == key) return v;
    return "";
}

Ktx2Texture read_ktx2(const std::vector<uint8_t>& b, const std::string& name) {
    auto bad = [&](const std::string& why) { throw Error(Error::Kind::BadInput, name + ": " + why); };
    auto u32 = [&](size_t at) {
        if (at + 4 > b.size()) bad("truncated");
        return static_cast<uint32_t>(b[at] | b[at + 1] << 8 | b[at + 2] << 16 | static_cast<uint32_t>(b[at + 3]) << 24);
    };
    auto u64 = [&](size_t at) { return static_cast<uint64_t>(u32(at)) | static_cast<uint64_t>(u32(at + 4)) << 32; };
    if (b.size() < 80 || !std::equal(std::begin(kIdentifier), std::end(kIdentifier), b.begin())) bad("not a KTX2 file");
    Ktx2Texture t;
    t.vk_format = u32(12);
    const bool half = t.vk_format == 97 || t.vk_format == 83;
    if (t.vk_format != 97 && t.vk_format != 109 && t.vk_format != 83 && t.vk_format != 103)
        bad("vkFormat " + std::to_string(t.vk_format) + " is not one fogmap reads (RGBA or RG, 16- or 32-bit float)");
    t.channels = t.vk_format == 97 || t.vk_format == 109 ? 4 : 2;
    const uint32_t width = u32(20), height = u32(24), depth = u32(28), layers = u32(32), faces = u32(36), count = std::max(1u, u32(40));
    if (u32(44) != 0) bad("supercompressed");
    if (width == 0 || width != height || depth != 0 || layers != 0 || (faces != 1 && faces != 6) || width > 65536 || count > 17)
        bad("not a square 2D or cube texture");
    t.size = static_cast<int>(width), t.faces = static_cast<int>(faces);
    const size_t texel = static_cast<size_t>(t.channels) * (half ? 2 : 4);
    for (uint32_t level = 0; level < count; ++level) {
        const size_t at = u64(80 + 24 * level), length = u64(88 + 24 * level);
        const size_t size = std::max<size_t>(1, width >> level), texels = size * size * faces;
        if (length != texels * texel || at > b.size() || length > b.size() - at) bad("level " + std::to_string(level) + " lies outside the file");
        std::vector<float> values(texels * t.channels);
        for (size_t i = 0; i < values.size(); ++i) {
            const uint8_t* p = b.data() + at + i * (half ? 2 : 4);
            if (half) {
                values[i] = half_to_float(static_cast<uint16_t>(p[0] | p[1] << 8));
            } else {
                std::memcpy(&values[i], p, 4);
            }
        }
        t.levels.push_back(std::move(values));
    }
    // Key/value data: length, key NUL value NUL, padded to 4.
    const size_t kvd = u32(56), kvd_end = kvd + u32(60);
    if (kvd_end > b.size()) bad("key/value data lies outside the file");
    for (size_t at = kvd; at + 4 <= kvd_end;) {
        const size_t length = u32(at);
        if (at + 4 + length > kvd_end) bad("a key/value entry runs past its data");
        const std::string entry(b.begin() + at + 4, b.begin() + at + 4 + length);
        const size_t nul = entry.find('\0');
        std::string value = nul == std::string::npos ? "" : entry.substr(nul + 1);
        if (!value.empty() && value.back() == '\0') value.pop_back();
        t.key_values.push_back({entry.substr(0, nul), value});
        at += 4 + (length + 3) / 4 * 4;
    }
    return t;
}

}  // namespace fogmap
