// Triangle meshes for precomputed radiance transfer: loaded through assimp
// (any format it reads; every mesh of the file merged, node transforms
// applied, smooth normals where the file has none), or made here (a ground
// plane, a sphere) for scenes and tests.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/latlong.h"

namespace fogmap {

struct TriangleMesh {
    std::vector<Vec3> positions, normals;  // per vertex, normals unit length
    std::vector<uint32_t> indices;         // three per triangle, counter-clockwise seen from outside
    size_t triangles() const { return indices.size() / 3; }
    void append(const TriangleMesh& other);
};

// Throws fogmap::Error naming the file: UnreadableInput (missing, assimp
// cannot parse it), BadInput (no triangles; NaN coordinates).
TriangleMesh load_mesh(const std::string& path);

// An n x n grid of quads on y = height, centred at (cx, cz), side `size`, normal +Y.
TriangleMesh ground_plane(double cx, double cz, double height, double size, int n);
// A UV sphere of `rings` x 2 rings quads, outward normals.
TriangleMesh uv_sphere(const Vec3& centre, double radius, int rings);

// Axis-aligned bounds.
void mesh_bounds(const TriangleMesh& mesh, Vec3& lo, Vec3& hi);

}  // namespace fogmap
