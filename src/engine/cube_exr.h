// OpenEXR cube maps (envmap = cube; Imf::CubeMap in ImfEnvmap.h) of
// fogmap's GL cubes (engine/cube.h): the six faces stacked +X, -X, +Y, -Y,
// +Z, -Z in one N x 6N image, each face in OpenEXR's own orientation.
//
// Each OpenEXR face covers the GL face of the same name, mirrored (seen
// from outside the cube): +-X and +-Z left to right (OpenEXR's +X face
// runs +z to the right, GL's -z), +-Y top to bottom (OpenEXR's +Y face
// starts at +z, GL's at -z). Each pixel here is the GL texel in its
// direction, copied exactly. Texels are at face-cell centres, as
// fogmap's lat-long pixels are (docs/design.md section 6): OpenEXR's own
// functions put pixel 0 on the cube's edge, so a reader that follows them
// exactly reads the map half a texel off, as it does fogmap's lat-long
// maps; the files say so to OpenImageIO (oiio:sampleborder = 0, without
// which it takes the border texels to lie on the cube's edges).
#pragma once
#include <vector>

#include "core/image.h"
#include "engine/cube.h"

namespace fogmap {

// For each pixel of the N x 6N image (row-major): the GL texel it holds
// (an index in cube_directions order) and its direction.
struct OpenExrCubeLayout {
    std::vector<size_t> gl_texel;
    std::vector<Vec3> direction;
};
OpenExrCubeLayout openexr_cube_layout(int size);

// One level as an N x 6N OpenEXR cube image.
Image openexr_cube_image(const CubeLevel& level);

// Every mip level OpenEXR gives the N x 6N image of chain[0] (MIPMAP_LEVELS,
// ROUND_DOWN): the chain's levels, then (below its smallest face) each face
// the solid-angle-weighted mean of the 2 x 2 texels above it, and, once
// faces are one texel, the rows' means (1 x 3, then 1 x 1, the map's mean),
// so that readers of mip-mapped files find every level they expect.
std::vector<Image> openexr_cube_mip_levels(const std::vector<CubeLevel>& chain);

}  // namespace fogmap
