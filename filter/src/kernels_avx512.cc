// Kernels for the avx512 instruction set: see kernels.inc, and filter/CMakeLists.txt for the flags.
#define IJPF_KERNEL_NS avx512
#define IJPF_KERNEL_NAME "avx512"
#include "kernels.inc"
