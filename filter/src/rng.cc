#include "ijpf/filter/rng.h"

#include <algorithm>

#include "kernels.h"

namespace ijpf::filter {

uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

Rng::Rng(uint64_t seed, uint64_t stream) : seed_(seed), stream_(stream) {
  // A SplitMix64 sequence started from (seed, stream) fills every word of state.
  uint64_t x = mix64(seed) ^ mix64(stream * 0xd1342543de82ef95ull + 0x632be59bd9b4e019ull);
  auto next = [&x] {
    x += 0x9e3779b97f4a7c15ull;
    return mix64(x);
  };
  for (auto& w : scalar_) w = next();
  for (auto& w : lanes_) w = next();
}

uint64_t Rng::next_u64() {
  uint64_t* s = scalar_;
  const uint64_t r = ((s[0] + s[3]) << 23 | (s[0] + s[3]) >> 41) + s[0];
  const uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = (s[3] << 45) | (s[3] >> 19);
  return r;
}

double Rng::uniform() { return static_cast<double>(next_u64() >> 11) * 0x1p-53; }

void Rng::fill_normal(float* out, std::size_t n) {
  using detail::kNormalsPerBlock;
  const std::size_t full = n / kNormalsPerBlock;
  detail::kernels().fill_normal(lanes_, out, full);
  const std::size_t rest = n - full * kNormalsPerBlock;
  if (rest > 0) {
    alignas(64) float tail[kNormalsPerBlock];
    detail::kernels().fill_normal(lanes_, tail, 1);
    std::copy(tail, tail + rest, out + full * kNormalsPerBlock);
  }
}

void Rng::fill_uniform(double* out, std::size_t n) {
  using detail::kUniformsPerBlock;
  const std::size_t full = n / kUniformsPerBlock;
  detail::kernels().fill_uniform(lanes_, out, full);
  const std::size_t rest = n - full * kUniformsPerBlock;
  if (rest > 0) {
    alignas(64) double tail[kUniformsPerBlock];
    detail::kernels().fill_uniform(lanes_, tail, 1);
    std::copy(tail, tail + rest, out + full * kUniformsPerBlock);
  }
}

}  // namespace ijpf::filter
