// Declarations of the registry's entries (src/core/kernels/list.h).
#pragma once
#include "core/kernel.h"

namespace fogmap {
#define FOGMAP_KERNEL(id) KernelInfo kernel_info_##id();
#include "core/kernels/list.h"
#undef FOGMAP_KERNEL
}  // namespace fogmap
