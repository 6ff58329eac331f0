// Kernels for the generic instruction set: see kernels.inc, and filter/CMakeLists.txt for the flags.
#define IJPF_KERNEL_NS generic
#define IJPF_KERNEL_NAME "generic"
#include "kernels.inc"
