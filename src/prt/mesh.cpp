#include "prt/mesh.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "core/error.h"

namespace fogmap {

void TriangleMesh::append(const TriangleMesh& other) {
    const uint32_t base = static_cast<uint32_t>(positions.size());
    positions.insert(positions.end(), other.positions.begin(), other.positions.end());
    normals.insert(normals.end(), other.normals.begin(), other.normals.end());
    for (uint32_t i : other.indices) indices.push_back(base + i);
}

TriangleMesh load_mesh(const std::string& path) {
    if (!std::filesystem::is_regular_file(path)) throw Error(Error::Kind::UnreadableInput, path + ": no such file");
    Assimp::Importer importer;
    const aiScene* scene = importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_GenSmoothNormals |
                                                       aiProcess_PreTransformVertices | aiProcess_SortByPType | aiProcess_FindDegenerates);
    if (!scene || !scene->mRootNode) throw Error(Error::Kind::UnreadableInput, path + ": cannot read the mesh: " + importer.GetErrorString());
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
    return mesh;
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
