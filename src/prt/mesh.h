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

// Throws fogmap::Error naming the file: UnreadableInput (missing, not a
// regular file, assimp cannot parse it), BadInput (no triangles; NaN
// coordinates; a PLY or OFF header that claims more elements than the file
// can hold or memory can take, checked before assimp allocates from it).
// A mesh wound inside out (clockwise seen from outside, so that the normals
// made for it point inwards) is turned the right way out, and said so in
// `warnings`; inward normals given by the file are only warned about.
TriangleMesh load_mesh(const std::string& path, std::vector<std::string>* warnings = nullptr);

// The element counts a PLY or OFF header claims, checked against the file's
// size and the memory available; throws Error(BadInput) naming the file.
// Other formats pass (assimp checks them against their data as it reads).
void check_mesh_header(const std::string& path);

// An n x n grid of quads on y = height, centred at (cx, cz), side `size`, normal +Y.
TriangleMesh ground_plane(double cx, double cz, double height, double size, int n);
// A UV sphere of `rings` x 2 rings quads, outward normals.
TriangleMesh uv_sphere(const Vec3& centre, double radius, int rings);

// Which way a mesh faces, each in [-1, 1]: `winding` is its signed volume
// about the bounds' centre over the sum of its terms' magnitudes (+1 for a
// closed counter-clockwise surface, -1 inside out, near 0 for an open sheet);
// `normals` the same for vertex normals against the direction from the centre.
// `against_faces` is the fraction of vertices whose normal points against
// the area-weighted normal of their triangles (by winding).
struct Orientation {
    double winding = 0, normals = 0, against_faces = 0;
};
Orientation orientation(const TriangleMesh& mesh);
// Reverses every triangle's winding and every normal.
void turn_inside_out(TriangleMesh& mesh);

// Axis-aligned bounds.
void mesh_bounds(const TriangleMesh& mesh, Vec3& lo, Vec3& hi);

}  // namespace fogmap
