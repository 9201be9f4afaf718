#include "prt/mesh.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <numbers>

#include "core/error.h"
#include "io/image_io.h"

namespace fogmap {

void TriangleMesh::append(const TriangleMesh& other) {
    const uint32_t base = static_cast<uint32_t>(positions.size());
    positions.insert(positions.end(), other.positions.begin(), other.positions.end());
    normals.insert(normals.end(), other.normals.begin(), other.normals.end());
    for (uint32_t i : other.indices) indices.push_back(base + i);
}

namespace {

// The least assimp allocates for each claimed element before it can tell
// the file is short (it sizes its arrays from the header: 2e9 of each from a
// 223-byte PLY took 23 GB and went on): a vertex's position and normal and
// their bookkeeping, a face's index array.
constexpr double kBytesPerVertex = 48, kBytesPerFace = 32;

[[noreturn]] void claims_too_much(const std::string& path, const std::string& what) {
    throw Error(Error::Kind::BadInput, path + ": its header claims " + what);
}

void check_claims(const std::string& path, double vertices, double faces, double least_bytes, double file_bytes) {
    char buf[256];
    if (least_bytes > file_bytes) {
        std::snprintf(buf, sizeof buf, "%.0f vertices and %.0f faces, which take at least %.0f bytes, but the file has %.0f: it is truncated or damaged",
                      vertices, faces, least_bytes, file_bytes);
        claims_too_much(path, buf);
    }
    const double needed = vertices * kBytesPerVertex + faces * kBytesPerFace, free = static_cast<double>(available_memory());
    if (free > 0 && needed > free) {
        std::snprintf(buf, sizeof buf, "%.0f vertices and %.0f faces; loading them needs %.1f GB of memory and %.1f GB is available", vertices, faces,
                      needed / 1e9, free / 1e9);
        claims_too_much(path, buf);
    }
}

// PLY: "element NAME COUNT" with its properties; binary elements have a
// fixed least size (a list at least its count), ASCII ones at least two
// characters a property (a digit and a separator).
void check_ply_header(const std::string& path, std::ifstream& in, double file_bytes) {
    static const std::map<std::string, int> sizes = {{"char", 1},  {"uchar", 1}, {"int8", 1},   {"uint8", 1},   {"short", 2},   {"ushort", 2},
                                                     {"int16", 2}, {"uint16", 2}, {"int", 4},   {"uint", 4},    {"int32", 4},   {"uint32", 4},
                                                     {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
    std::string line;
    bool ascii = true;
    double least = 0, vertices = 0, faces = 0, count = 0, element_bytes = 0;
    auto close_element = [&] { least += count * element_bytes; };
    for (int lines = 0; std::getline(in, line) && lines < 100000; ++lines) {
        std::istringstream words(line);
        std::string key;
        words >> key;
        if (key == "format") {
            std::string kind;
            words >> kind;
            ascii = kind == "ascii";
        } else if (key == "element") {
            close_element();
            std::string name;
            words >> name >> count;
            if (!words || !(count >= 0)) claims_too_much(path, "an element without a count: " + line);
            element_bytes = 0;
            if (name == "vertex") vertices = count;
            if (name == "face") faces = count;
        } else if (key == "property") {
            std::string type;
            words >> type;
            if (type == "list") words >> type;  // the count's type: a list holds at least its count
            const auto it = sizes.find(type);
            element_bytes += ascii ? 2 : (it == sizes.end() ? 1 : it->second);
        } else if (key == "end_header") {
            close_element();
            const double header = static_cast<double>(in.tellg());
            check_claims(path, vertices, faces, header + least, file_bytes);
            return;
        }
    }
}

// OFF: "[C|N|ST...]OFF", then "vertices faces edges"; a vertex line is at
// least "0 0 0\n" (6 bytes), a face line at least "3 0 0 0\n" (8 bytes).
void check_off_header(const std::string& path, std::ifstream& in, double file_bytes) {
    std::string line;
    for (int lines = 0; std::getline(in, line) && lines < 1000; ++lines) {
        const size_t off = line.find("OFF");
        if (off != std::string::npos) line = line.substr(off + 3);
        std::istringstream words(line);
        double vertices = 0, faces = 0;
        if (words >> vertices >> faces) {
            if (!(vertices >= 0 && faces >= 0)) claims_too_much(path, "negative element counts");
            check_claims(path, vertices, faces, static_cast<double>(in.tellg()) + 6 * vertices + 8 * faces, file_bytes);
            return;
        }
    }
}

}  // namespace

void check_mesh_header(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(Error::Kind::UnreadableInput, path + ": cannot open");
    const double file_bytes = static_cast<double>(std::filesystem::file_size(path));
    std::string first;
    std::getline(in, first);
    if (first.rfind("ply", 0) == 0) return check_ply_header(path, in, file_bytes);
    std::string ext = std::filesystem::path(path).extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (ext == ".off" || first.find("OFF") != std::string::npos) {
        in.seekg(0);
        check_off_header(path, in, file_bytes);
    }
}

TriangleMesh load_mesh(const std::string& path, std::vector<std::string>* warnings) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw Error(Error::Kind::UnreadableInput, path + ": no such file");
    if (std::filesystem::is_directory(path, ec)) throw Error(Error::Kind::UnreadableInput, path + ": is a folder, not a mesh");
    if (!std::filesystem::is_regular_file(path, ec))
        throw Error(Error::Kind::UnreadableInput, path + ": is not a regular file (a pipe, device or socket); give a mesh file");
    check_mesh_header(path);
    Assimp::Importer importer;
    // Read as the file has it first, to know whether it gave normals; then
    // the steps that need the unjoined vertices (normals), in assimp's order.
    const aiScene* scene = importer.ReadFile(path, aiProcess_Triangulate | aiProcess_PreTransformVertices | aiProcess_SortByPType);
    if (!scene || !scene->mRootNode) throw Error(Error::Kind::UnreadableInput, path + ": cannot read the mesh: " + importer.GetErrorString());
    bool file_normals = true;  // every mesh came with its own
    for (unsigned m = 0; m < scene->mNumMeshes; ++m) file_normals &= scene->mMeshes[m]->HasNormals();
    scene = importer.ApplyPostProcessing(aiProcess_GenSmoothNormals | aiProcess_JoinIdenticalVertices | aiProcess_FindDegenerates);  // normals only where none
    if (!scene) throw Error(Error::Kind::UnreadableInput, path + ": cannot make its normals: " + importer.GetErrorString());
    TriangleMesh mesh;
    for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
        const aiMesh* in = scene->mMeshes[m];
        if (!(in->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) || !in->HasNormals()) continue;
        const uint32_t base = static_cast<uint32_t>(mesh.positions.size());
        for (unsigned v = 0; v < in->mNumVertices; ++v) {
            const aiVector3D p = in->mVertices[v], n = in->mNormals[v];
            if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
                throw Error(Error::Kind::BadInput, path + ": a vertex with a non-finite coordinate");
            const double len = std::sqrt(static_cast<double>(n.x) * n.x + static_cast<double>(n.y) * n.y + static_cast<double>(n.z) * n.z);
            mesh.positions.push_back({p.x, p.y, p.z});
            mesh.normals.push_back(len > 0 && std::isfinite(len) ? Vec3{n.x / len, n.y / len, n.z / len} : Vec3{0, 1, 0});
        }
        for (unsigned f = 0; f < in->mNumFaces; ++f)
            if (in->mFaces[f].mNumIndices == 3)
                for (int k = 0; k < 3; ++k) mesh.indices.push_back(base + in->mFaces[f].mIndices[k]);
    }
    if (mesh.indices.empty()) throw Error(Error::Kind::BadInput, path + ": has no triangles");
    // Inside out: the triangles wind clockwise seen from outside and the
    // normals point in (both measured, so that a sheet or a mesh with
    // inconsistent faces is left alone). Made normals follow the winding and
    // are turned; a file's own are the user's, and only warned about.
    const Orientation o = orientation(mesh);
    if (!file_normals && o.winding < -0.5 && o.normals < 0) {
        turn_inside_out(mesh);
        if (warnings)
            warnings->push_back(path + ": is inside out (its triangles wind clockwise seen from outside, so the normals made for it pointed inwards); "
                                       "it was turned the right way out");
    } else if (file_normals && o.normals < -0.5 && warnings) {
        warnings->push_back(path + ": its normals point into the mesh; its transfer will be mostly zero (flip its normals in the file if that is not meant)");
    } else if (file_normals && o.winding > 0.5 && o.against_faces > 0.5 && warnings) {
        // STL facet normals often disagree with the facets (assimp-testmodels' STL/Wuson.stl: 1242 of 2117 vertices).
        char share[32];
        std::snprintf(share, sizeof share, "%.0f%%", 100 * o.against_faces);
        warnings->push_back(path + ": " + share + " of its normals point against its triangles, which wind outwards; its transfer will be dark there "
                                   "(remove the normals from the file and fogmap makes them from the winding)");
    }
    return mesh;
}

Orientation orientation(const TriangleMesh& mesh) {
    Vec3 lo, hi;
    mesh_bounds(mesh, lo, hi);
    const Vec3 c{0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y), 0.5 * (lo.z + hi.z)};
    // Signed volume about the bounds' centre, (1/6) sum (p0 - c) . ((p1 - c) x (p2 - c)), over the sum of
    // its terms' magnitudes: +1 for a closed counter-clockwise surface star-shaped about c, -1 inside out.
    // Each vertex also sums its triangles' area-weighted normals (by winding).
    double signed_sum = 0, magnitude = 0;
    std::vector<Vec3> face_normal(mesh.positions.size(), Vec3{0, 0, 0});
    for (size_t t = 0; t < mesh.triangles(); ++t) {
        Vec3 p[3];
        for (int k = 0; k < 3; ++k) {
            const Vec3& q = mesh.positions[mesh.indices[3 * t + k]];
            p[k] = {q.x - c.x, q.y - c.y, q.z - c.z};
        }
        const double v = dot(p[0], cross(p[1], p[2]));
        signed_sum += v, magnitude += std::abs(v);
        const Vec3 n = cross({p[1].x - p[0].x, p[1].y - p[0].y, p[1].z - p[0].z}, {p[2].x - p[0].x, p[2].y - p[0].y, p[2].z - p[0].z});
        for (int k = 0; k < 3; ++k) {
            Vec3& f = face_normal[mesh.indices[3 * t + k]];
            f = {f.x + n.x, f.y + n.y, f.z + n.z};
        }
    }
    size_t against = 0;
    for (size_t v = 0; v < mesh.positions.size(); ++v) against += dot(face_normal[v], mesh.normals[v]) < 0;
    double normal_sum = 0, normal_magnitude = 0;
    for (size_t v = 0; v < mesh.positions.size(); ++v) {
        const Vec3 d{mesh.positions[v].x - c.x, mesh.positions[v].y - c.y, mesh.positions[v].z - c.z};
        const double s = dot(mesh.normals[v], d);
        normal_sum += s, normal_magnitude += std::abs(s);
    }
    return {magnitude > 0 ? signed_sum / magnitude : 0.0, normal_magnitude > 0 ? normal_sum / normal_magnitude : 0.0,
            mesh.positions.empty() ? 0.0 : static_cast<double>(against) / mesh.positions.size()};
}

void turn_inside_out(TriangleMesh& mesh) {
    for (size_t t = 0; t < mesh.triangles(); ++t) std::swap(mesh.indices[3 * t + 1], mesh.indices[3 * t + 2]);
    for (Vec3& n : mesh.normals) n = {-n.x, -n.y, -n.z};
}

TriangleMesh ground_plane(double cx, double cz, double height, double size, int n) {
    TriangleMesh m;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
            m.positions.push_back({cx + size * (i / static_cast<double>(n) - 0.5), height, cz + size * (j / static_cast<double>(n) - 0.5)});
            m.normals.push_back({0, 1, 0});
        }
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const uint32_t a = j * (n + 1) + i, b = a + 1, c = a + (n + 1), d = c + 1;
            // Counter-clockwise seen from +Y: a, c, b and b, c, d.
            m.indices.insert(m.indices.end(), {a, c, b, b, c, d});
        }
    return m;
}

TriangleMesh uv_sphere(const Vec3& centre, double radius, int rings) {
    TriangleMesh m;
    const int segments = 2 * rings;
    for (int r = 0; r <= rings; ++r) {
        const double theta = std::numbers::pi * r / rings;
        for (int s = 0; s <= segments; ++s) {
            const double phi = 2 * std::numbers::pi * s / segments;
            const Vec3 n{std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi)};
            m.normals.push_back(n);
            m.positions.push_back({centre.x + radius * n.x, centre.y + radius * n.y, centre.z + radius * n.z});
        }
    }
    for (int r = 0; r < rings; ++r)
        for (int s = 0; s < segments; ++s) {
            const uint32_t a = r * (segments + 1) + s, b = a + 1, c = a + (segments + 1), d = c + 1;
            if (r > 0) m.indices.insert(m.indices.end(), {a, b, c});
            if (r + 1 < rings) m.indices.insert(m.indices.end(), {b, d, c});
        }
    return m;
}

void mesh_bounds(const TriangleMesh& mesh, Vec3& lo, Vec3& hi) {
    lo = {INFINITY, INFINITY, INFINITY}, hi = {-INFINITY, -INFINITY, -INFINITY};
    for (const Vec3& p : mesh.positions) {
        lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
        hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
    }
}

}  // namespace fogmap
