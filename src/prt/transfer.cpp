#include "prt/transfer.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>

#include "core/error.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "io/image_io.h"
#include "sh/real_sh_basis.h"

namespace fogmap {
namespace {

constexpr double kPi = std::numbers::pi;
// The Fibonacci set converges as ~1/N on the smooth unshadowed integrand but
// only as N^-0.63 where visibility cuts it: measured on the sphere over a
// plane (tests/test_prt.cpp, worst of 10 plane vertices against brute force):
// 1.17e-3 of the unshadowed norm at 16384 rays, 4.9e-4 at 65536.
int shadowed_rays_for_error(double error) {
    const double n = 16384.0 * std::pow(1.17e-3 / error, 1 / 0.63);
    int count = 64;
    while (count < n && count < (1 << 20)) count *= 2;
    return count;
}

Vec3 normalized(const Vec3& v) {
    const double l = std::sqrt(dot(v, v));
    return {v.x / l, v.y / l, v.z / l};
}

// A tangent frame of n, the same for every call (deterministic).
void frame(const Vec3& n, Vec3& t, Vec3& b) {
    t = normalized(std::abs(n.y) < 0.9 ? cross({0, 1, 0}, n) : cross({1, 0, 0}, n));
    b = cross(n, t);
}

// Cosine-weighted directions of a spherical Fibonacci set in the local
// frame (z = the normal): points of the unit disk at equal area, lifted.
std::vector<Vec3> cosine_directions(int count) {
    std::vector<Vec3> d(count);
    const double golden = kPi * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < count; ++i) {
        const double r = std::sqrt((i + 0.5) / count), phi = i * golden;
        d[i] = {r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0, 1 - r * r))};
    }
    return d;
}

Vec3 to_world(const Vec3& l, const Vec3& t, const Vec3& b, const Vec3& n) {
    return {l.x * t.x + l.y * b.x + l.z * n.x, l.x * t.y + l.y * b.y + l.z * n.y, l.x * t.z + l.y * b.z + l.z * n.z};
}

// Clamped cosine A_l = 2 pi int_0^1 x P_l(x) dx.
double clamped_cosine_coefficient(int l) {
    if (l == 0) return kPi;
    if (l == 1) return 2 * kPi / 3;
    if (l % 2) return 0.0;
    // 2 pi (-1)^(l/2 - 1) l! / (2^l (l - 1) (l + 2) ((l/2)!)^2), by lgamma for range.
    const double log_mag = std::lgamma(l + 1.0) - l * std::log(2.0) - std::log(l - 1.0) - std::log(l + 2.0) - 2 * std::lgamma(l / 2 + 1.0);
    return 2 * kPi * ((l / 2 - 1) % 2 ? -1.0 : 1.0) * std::exp(log_mag);
}

// Embree scene of a mesh, released on every path out.
struct RayScene {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    explicit RayScene(const TriangleMesh& mesh) {
        device = rtcNewDevice(nullptr);
        if (!device) throw std::runtime_error("Embree: cannot create a device");
        scene = rtcNewScene(device);
        RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
        auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.positions.size()));
        for (size_t i = 0; i < mesh.positions.size(); ++i)
            v[3 * i] = static_cast<float>(mesh.positions[i].x), v[3 * i + 1] = static_cast<float>(mesh.positions[i].y), v[3 * i + 2] = static_cast<float>(mesh.positions[i].z);
        auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), mesh.triangles()));
        std::memcpy(idx, mesh.indices.data(), mesh.indices.size() * sizeof(unsigned));
        rtcCommitGeometry(g);
        rtcAttachGeometry(scene, g);
        rtcReleaseGeometry(g);
        rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
        rtcCommitScene(scene);
    }
    ~RayScene() {
        if (scene) rtcReleaseScene(scene);
        if (device) rtcReleaseDevice(device);
    }
    RayScene(const RayScene&) = delete;
    RayScene& operator=(const RayScene&) = delete;
    // The first hit along the ray: primitive and barycentrics, or false.
    bool intersect(const Vec3& o, const Vec3& d, unsigned& prim, float& u, float& v) const {
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        RTCRayHit rh{};
        rh.ray.org_x = static_cast<float>(o.x), rh.ray.org_y = static_cast<float>(o.y), rh.ray.org_z = static_cast<float>(o.z);
        rh.ray.dir_x = static_cast<float>(d.x), rh.ray.dir_y = static_cast<float>(d.y), rh.ray.dir_z = static_cast<float>(d.z);
        rh.ray.tnear = 0.0f, rh.ray.tfar = INFINITY, rh.ray.mask = 0xFFFFFFFFu;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene, &context, &rh);
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
        prim = rh.hit.primID, u = rh.hit.u, v = rh.hit.v;
        return true;
    }
};

}  // namespace

std::vector<double> unshadowed_transfer(const Vec3& n, int bands, double albedo) {
    std::vector<double> y(static_cast<size_t>(bands) * bands);
    real_sh_basis(n, bands, y.data());
    for (int l = 0; l < bands; ++l)
        for (int m = -l; m <= l; ++m) y[l * l + l + m] *= albedo / kPi * clamped_cosine_coefficient(l);
    return y;
}

int rays_for_error(int bands, double error, double* achieved) {
    const int k = bands * bands;
    std::vector<double> y(k);
    for (int count = 64; count <= 65536; count *= 2) {
        const std::vector<Vec3> dirs = cosine_directions(count);
        double worst = 0;
        for (int i = 0; i < 24; ++i) {  // normals of a Fibonacci sphere
            const double z = 1 - (i + 0.5) / 12.0, r = std::sqrt(std::max(0.0, 1 - z * z)), phi = i * kPi * (3 - std::sqrt(5.0));
            const Vec3 n{r * std::cos(phi), z, r * std::sin(phi)};
            Vec3 t, b;
            frame(n, t, b);
            std::vector<double> est(k, 0.0);
            for (const Vec3& l : dirs) {
                real_sh_basis(to_world(l, t, b, n), bands, y.data());
                for (int j = 0; j < k; ++j) est[j] += y[j] / count;
            }
            const std::vector<double> exact = unshadowed_transfer(n, bands, 1.0);
            double num = 0, den = 0;
            for (int j = 0; j < k; ++j) num += (est[j] - exact[j]) * (est[j] - exact[j]), den += exact[j] * exact[j];
            worst = std::max(worst, std::sqrt(num / den));
        }
        if (worst <= error || count == 65536) {
            if (achieved) *achieved = worst;
            return std::max(count, shadowed_rays_for_error(error));
        }
    }
    return 65536;
}

Transfer compute_transfer(const TriangleMesh& mesh, const TransferOptions& o) {
    if (o.bands < 1 || o.bands > 16) throw_invalid("bands must lie in [1, 16]");
    if (o.bounces < 0 || o.bounces > 8) throw_invalid("bounces must lie in [0, 8]");
    if (!(o.albedo >= 0 && o.albedo <= 1)) throw_invalid("albedo must lie in [0, 1]");
    if (o.rays == 0 && !(o.error > 0 && o.error < 1)) throw_invalid("error must lie in (0, 1)");
    if (o.rays < 0 || o.rays > 1 << 20) throw_invalid("rays must lie in [1, 1048576]");
    const auto t0 = std::chrono::steady_clock::now();
    Transfer out;
    out.bands = o.bands, out.bounces = o.bounces, out.albedo = o.albedo;
    out.rays = o.rays > 0 ? o.rays : rays_for_error(o.bands, o.error, &out.unshadowed_error);
    const int k = o.bands * o.bands;
    const size_t nv = mesh.positions.size();
    const std::vector<Vec3> dirs = cosine_directions(out.rays);
    const RayScene rays(mesh);
    Vec3 lo, hi;
    mesh_bounds(mesh, lo, hi);
    const double eps = 1e-5 * std::sqrt(dot({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z}, {hi.x - lo.x, hi.y - lo.y, hi.z - lo.z}));

    // Progress by vertices done over all passes, reported every ~1M rays
    // (a fraction of a second), not per block: a block of 65536-ray
    // vertices is minutes.
    std::atomic<uint64_t> vertices_done{0};
    const uint64_t vertices_total = static_cast<uint64_t>(nv) * (o.bounces + 1);
    const uint64_t report_every = std::max<uint64_t>(1, (1u << 20) / static_cast<uint64_t>(out.rays));
    std::vector<double> direct(nv * k, 0.0), previous, total;
    // Pass 0: shadowed transfer; pass b: one more bounce of pass b - 1's.
    for (int pass = 0; pass <= o.bounces; ++pass) {
        std::vector<double> current(nv * k, 0.0);
        const int blocks = static_cast<int>((nv + 255) / 256);
        parallel_for(blocks, [&](int block) {
            std::vector<double> y(k);
            for (size_t v = static_cast<size_t>(block) * 256; v < std::min(nv, static_cast<size_t>(block + 1) * 256); ++v) {
                const Vec3 n = mesh.normals[v], origin{mesh.positions[v].x + eps * n.x, mesh.positions[v].y + eps * n.y, mesh.positions[v].z + eps * n.z};
                Vec3 t, b;
                frame(n, t, b);
                double* T = &current[v * k];
                for (const Vec3& l : dirs) {
                    const Vec3 d = to_world(l, t, b, n);
                    unsigned prim;
                    float u, w;
                    const bool hit = rays.intersect(origin, d, prim, u, w);
                    if (pass == 0) {
                        if (hit) continue;
                        real_sh_basis(d, o.bands, y.data());
                        for (int j = 0; j < k; ++j) T[j] += y[j];
                    } else if (hit) {
                        const uint32_t* tri = &mesh.indices[3 * static_cast<size_t>(prim)];
                        const double bary[3] = {1.0 - u - w, u, w};
                        Vec3 nh{0, 0, 0};
                        for (int c = 0; c < 3; ++c) nh = {nh.x + bary[c] * mesh.normals[tri[c]].x, nh.y + bary[c] * mesh.normals[tri[c]].y, nh.z + bary[c] * mesh.normals[tri[c]].z};
                        if (dot(nh, d) > 0) continue;  // the back of a surface: no light leaves it towards us
                        for (int c = 0; c < 3; ++c)
                            for (int j = 0; j < k; ++j) T[j] += bary[c] * previous[tri[c] * static_cast<size_t>(k) + j];
                    }
                }
                for (int j = 0; j < k; ++j) T[j] *= o.albedo / out.rays;
                if (const uint64_t done = ++vertices_done; done % report_every == 0 || done == vertices_total)
                    report_work_progress(pass == 0 ? "shadows" : "interreflections", static_cast<double>(done) / vertices_total);
            }
        });
        total = pass == 0 ? current : total;
        if (pass > 0)
            for (size_t i = 0; i < total.size(); ++i) total[i] += current[i];
        previous = std::move(current);
        out.rays_cast += static_cast<uint64_t>(nv) * out.rays;
    }
    out.coefficients.assign(total.begin(), total.end());
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

void write_transfer(const std::string& path, const TriangleMesh& mesh, const Transfer& t) {
    std::string bytes;
    auto put = [&](const void* p, size_t n) { bytes.append(static_cast<const char*>(p), n); };
    put("FOGPRT1", 8);
    const uint32_t header[5] = {static_cast<uint32_t>(mesh.positions.size()), static_cast<uint32_t>(mesh.triangles()), static_cast<uint32_t>(t.bands),
                                static_cast<uint32_t>(t.bounces), static_cast<uint32_t>(t.rays)};
    put(header, sizeof header);
    const float albedo = static_cast<float>(t.albedo);
    put(&albedo, sizeof albedo);
    for (const auto* list : {&mesh.positions, &mesh.normals})
        for (const Vec3& p : *list) {
            const float f[3] = {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
            put(f, sizeof f);
        }
    put(mesh.indices.data(), mesh.indices.size() * sizeof(uint32_t));
    put(t.coefficients.data(), t.coefficients.size() * sizeof(float));
    write_file(path, bytes.data(), bytes.size());
}

void read_transfer(const std::string& path, TriangleMesh& mesh, Transfer& t) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(Error::Kind::UnreadableInput, path + ": cannot open");
    char magic[8];
    uint32_t h[5];
    float albedo;
    in.read(magic, 8).read(reinterpret_cast<char*>(h), sizeof h).read(reinterpret_cast<char*>(&albedo), sizeof albedo);
    if (!in || std::memcmp(magic, "FOGPRT1", 8) != 0) throw Error(Error::Kind::BadInput, path + ": not a fogmap transfer file");
    const uint64_t expected = 8 + sizeof h + 4 + 24ull * h[0] + 12ull * h[1] + 4ull * h[0] * h[2] * h[2];
    if (h[2] < 1 || h[2] > 16 || std::filesystem::file_size(path) != expected) throw Error(Error::Kind::BadInput, path + ": truncated or inconsistent");
    mesh = TriangleMesh{};
    std::vector<float> f(6ull * h[0]);
    in.read(reinterpret_cast<char*>(f.data()), static_cast<std::streamsize>(f.size() * 4));
    for (uint32_t i = 0; i < h[0]; ++i) mesh.positions.push_back({f[3 * i], f[3 * i + 1], f[3 * i + 2]});
    for (uint32_t i = 0; i < h[0]; ++i) mesh.normals.push_back({f[3 * (h[0] + i)], f[3 * (h[0] + i) + 1], f[3 * (h[0] + i) + 2]});
    mesh.indices.resize(3ull * h[1]);
    in.read(reinterpret_cast<char*>(mesh.indices.data()), static_cast<std::streamsize>(mesh.indices.size() * 4));
    t = Transfer{};
    t.bands = static_cast<int>(h[2]), t.bounces = static_cast<int>(h[3]), t.rays = static_cast<int>(h[4]), t.albedo = albedo;
    t.coefficients.resize(static_cast<size_t>(h[0]) * h[2] * h[2]);
    in.read(reinterpret_cast<char*>(t.coefficients.data()), static_cast<std::streamsize>(t.coefficients.size() * 4));
    if (!in) throw Error(Error::Kind::UnreadableInput, path + ": cannot read");
    auto all_finite = [](const auto& values) { return std::all_of(values.begin(), values.end(), [](auto v) { return std::isfinite(v); }); };
    if (!all_finite(f) || !all_finite(t.coefficients) || !std::isfinite(albedo))
        throw Error(Error::Kind::BadInput, path + ": holds NaN or infinite positions, normals or coefficients; fogmap transfer never writes them (a damaged file?)");
    for (uint32_t i : mesh.indices)
        if (i >= h[0]) throw Error(Error::Kind::BadInput, path + ": an index beyond the vertices");
}

}  // namespace fogmap
