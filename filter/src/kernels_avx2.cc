// Kernels for the avx2 instruction set: see kernels.inc, and filter/CMakeLists.txt for the flags.
#define IJPF_KERNEL_NS avx2
#define IJPF_KERNEL_NAME "avx2"
#include "kernels.inc"
