// Picks the kernel variant for this CPU once, at first use.
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

#include "kernels.h"

namespace ijpf::filter::detail {
namespace generic { extern const Kernels kKernels; }
#if IJPF_HAVE_X86_KERNELS
namespace avx2 { extern const Kernels kKernels; }
namespace avx512 { extern const Kernels kKernels; }
#endif

int available_kernels(const Kernels** out, int max) {
  int n = 0;
#if IJPF_HAVE_X86_KERNELS
  __builtin_cpu_init();
  if (n < max && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
      __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl"))
    out[n++] = &avx512::kKernels;
  if (n < max && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
      __builtin_cpu_supports("bmi2"))
    out[n++] = &avx2::kKernels;
#endif
  if (n < max) out[n++] = &generic::kKernels;
  return n;
}

namespace {
const Kernels& choose() {
  const Kernels* all[3];
  const int n = available_kernels(all, 3);
  const char* forced = std::getenv("IJPF_SIMD");
  if (forced == nullptr || *forced == '\0') return *all[0];
  for (int i = 0; i < n; ++i)
    if (std::strcmp(all[i]->name, forced) == 0) return *all[i];
  throw std::runtime_error(std::string("IJPF_SIMD=") + forced +
                           ": not available on this CPU (expected generic, avx2 or avx512)");
}
}  // namespace

const Kernels& kernels() {
  static const Kernels& chosen = choose();
  return chosen;
}

}  // namespace ijpf::filter::detail
