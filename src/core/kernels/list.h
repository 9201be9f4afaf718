// The kernel registry, in the order `fogmap kernel --list` prints it. Each
// line names a file src/core/kernels/<file>.cpp defining
// KernelInfo kernel_info_<id>(); adding a kernel is that file, this line
// and its test. (Included with FOGMAP_KERNEL defined; no include guard.)
FOGMAP_KERNEL(psf)
FOGMAP_KERNEL(higher_orders)
FOGMAP_KERNEL(depth)
FOGMAP_KERNEL(psf_factored)
FOGMAP_KERNEL(npsf)
FOGMAP_KERNEL(cosine)
FOGMAP_KERNEL(phong)
FOGMAP_KERNEL(vmf)
FOGMAP_KERNEL(ggx)
