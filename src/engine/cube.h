// Cube maps in the OpenGL / Vulkan convention (docs/design.md section 17):
// faces +X, -X, +Y, -Y, +Z, -Z; texel (i, j) of an N x N face has
// s = (i + 1/2) / N, t = (j + 1/2) / N, row j = 0 stored first, and
//     sc = 2 s - 1, tc = 2 t - 1,
//     +X: ( 1, -tc, -sc)   -X: (-1, -tc,  sc)
//     +Y: (sc,   1,  tc)   -Y: (sc,  -1, -tc)
//     +Z: (sc, -tc,   1)   -Z: (-sc, -tc, -1)
// (the GL specification's major-axis table, inverted). The axes are those
// of fogmap's lat-long maps (+y up, longitude 0 = +z, core/latlong.h), so
// a cube texel and the lat-long pixel in its direction hold the same light.
#pragma once
#include <vector>

#include "core/latlong.h"

namespace fogmap {

constexpr int kCubeFaces = 6;
const char* cube_face_name(int face);  // "+X" ... "-Z"

// Unit direction of texel (i, j) of `face` on an N x N face.
Vec3 cube_texel_direction(int face, int i, int j, int size);
// Unit direction of face coordinates (sc, tc) in [-1, 1].
Vec3 cube_face_direction(int face, double sc, double tc);
// The face a direction falls on and its (sc, tc) in [-1, 1].
void cube_face_of(const Vec3& dir, int& face, double& sc, double& tc);
// Solid angle of texel (i, j) of an N x N face (exact: the area of the
// projected square, Girard's formula on its corners' atan terms).
double cube_texel_solid_angle(int i, int j, int size);

// Every texel's direction, face-major then row-major: index
// (face * size + j) * size + i, the order a cube's level is stored in.
std::vector<Vec3> cube_directions(int size);

// One level of a cube map: 6 faces of size x size RGB texels, in the order of cube_directions.
struct CubeLevel {
    int size = 0;
    std::vector<float> rgb;
};

}  // namespace fogmap
