#include "engine/cube.h"

#include <cmath>

namespace fogmap {
namespace {
Vec3 normalised(const Vec3& v) {
    const double n = std::sqrt(dot(v, v));
    return {v.x / n, v.y / n, v.z / n};
}
// The solid angle of the face region [-1, sc] x [-1, tc] up to a constant:
// atan2(sc tc, sqrt(sc^2 + tc^2 + 1)) (the projected-area integral of
// 1 / (1 + u^2 + v^2)^(3/2)).
double area_to_origin(double sc, double tc) { return std::atan2(sc * tc, std::sqrt(sc * sc + tc * tc + 1.0)); }
}  // namespace

const char* cube_face_name(int face) {
    static const char* names[kCubeFaces] = {"+X", "-X", "+Y", "-Y", "+Z", "-Z"};
    return face >= 0 && face < kCubeFaces ? names[face] : "?";
}

Vec3 cube_face_direction(int face, double sc, double tc) {
    switch (face) {
        case 0: return normalised({1.0, -tc, -sc});
        case 1: return normalised({-1.0, -tc, sc});
        case 2: return normalised({sc, 1.0, tc});
        case 3: return normalised({sc, -1.0, -tc});
        case 4: return normalised({sc, -tc, 1.0});
        default: return normalised({-sc, -tc, -1.0});
    }
}

Vec3 cube_texel_direction(int face, int i, int j, int size) {
    return cube_face_direction(face, 2.0 * (i + 0.5) / size - 1.0, 2.0 * (j + 0.5) / size - 1.0);
}

void cube_face_of(const Vec3& d, int& face, double& sc, double& tc) {
    const double ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
    if (ax >= ay && ax >= az) {
        face = d.x > 0 ? 0 : 1;
        sc = (d.x > 0 ? -d.z : d.z) / ax;
        tc = -d.y / ax;
    } else if (ay >= az) {
        face = d.y > 0 ? 2 : 3;
        sc = d.x / ay;
        tc = (d.y > 0 ? d.z : -d.z) / ay;
    } else {
        face = d.z > 0 ? 4 : 5;
        sc = (d.z > 0 ? d.x : -d.x) / az;
        tc = -d.y / az;
    }
}

double cube_texel_solid_angle(int i, int j, int size) {
    const double x0 = 2.0 * i / size - 1.0, x1 = 2.0 * (i + 1) / size - 1.0;
    const double y0 = 2.0 * j / size - 1.0, y1 = 2.0 * (j + 1) / size - 1.0;
    return area_to_origin(x1, y1) - area_to_origin(x0, y1) - area_to_origin(x1, y0) + area_to_origin(x0, y0);
}

std::vector<Vec3> cube_directions(int size) {
    std::vector<Vec3> dirs;
    dirs.reserve(static_cast<size_t>(kCubeFaces) * size * size);
    for (int f = 0; f < kCubeFaces; ++f)
        for (int j = 0; j < size; ++j)
            for (int i = 0; i < size; ++i) dirs.push_back(cube_texel_direction(f, i, j, size));
    return dirs;
}

}  // namespace fogmap
