// fogmap: analytic single-scattering fog for image-based lighting, as a
// library. One header for all of it; link the CMake target fogmap::fogmap
// (find_package(fogmap CONFIG)) or pkg-config's fogmap.
//
//   fogmap::core      numerics: F(u,v), airlight, PSF/NPSF, kernels, Image
//   fogmap::sh        spherical harmonics of lat-long maps (libsharp)
//   fogmap::io        reading and writing maps (OpenImageIO, OpenEXR, OCIO)
//   fogmap::pixel     pixel-space numerics: exact stencils and the split method
//   fogmap::pipeline  the convolve job: fogged, airlight and prefiltered maps
// Precomputed radiance transfer is its own package: <fogmap/prt/transfer.h>,
// fogmap::prt (pkg-config fogmap-prt).
#pragma once

#include "fogmap_version.h"

#include "core/airlight.h"
#include "core/brdf.h"
#include "core/error.h"
#include "core/image.h"
#include "core/kernel.h"
#include "core/latlong.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "core/runtime_basis.h"
#include "core/psf.h"
#include "core/special_f.h"
#include "core/surface.h"
#include "core/zonal.h"
#include "sh/latlong_sh.h"
#include "sh/sh_transform.h"
#include "io/brdf_io.h"
#include "io/image_io.h"
#include "pixel/direct.h"
#include "pixel/split.h"
#include "pipeline/convolve.h"
#include "pipeline/effective_brdf.h"
#include "pipeline/runtime_output.h"
#include "pipeline/staging.h"
