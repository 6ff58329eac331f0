// Seeded random numbers for the estimators: no global state, every draw from a generator that the
// caller seeds (and writes the seed of to its outputs).
#pragma once

#include <cstddef>
#include <cstdint>

namespace ijpf::filter {

// 16 interleaved xoshiro256++ streams (Blackman and Vigna) for batched, vectorized draws, plus one
// scalar stream for single draws. Batched standard normals use Box-Muller on float polynomials
// (about 0.4 ns each with AVX-512 here, see BENCHMARKS.md); their tails are cut at 5.65 sigma.
class Rng {
 public:
  // Streams with different (seed, stream) pairs are independent for all practical purposes; the
  // estimators derive one stream per block of particles so that results do not depend on the
  // number of threads.
  explicit Rng(uint64_t seed, uint64_t stream = 0);

  uint64_t seed() const { return seed_; }
  uint64_t stream() const { return stream_; }

  uint64_t next_u64();
  // Uniform on [0, 1), 53 bits.
  double uniform();

  // Batched draws. The batch order is fixed: the same generator state gives the same numbers.
  void fill_normal(float* out, std::size_t n);
  void fill_uniform(double* out, std::size_t n);

 private:
  uint64_t seed_;
  uint64_t stream_;
  uint64_t scalar_[4];
  alignas(64) uint64_t lanes_[4 * 16];
};

// SplitMix64 finalizer, used to derive seeds.
uint64_t mix64(uint64_t x);

}  // namespace ijpf::filter
