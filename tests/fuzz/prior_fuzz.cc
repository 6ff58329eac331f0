// Prior files: a validated prior or a PriorError on one line naming the source.
#include <string>

#include "fuzz_util.h"
#include "ijpf/filter/prior.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const ijpf::filter::Prior p = ijpf::filter::parse_prior(text, "fuzz.json");
    // What was accepted is within the bounds the filter relies on.
    if ((p.std.array() <= 0).any() || !p.mean.allFinite() || p.std.maxCoeff() > ijpf::filter::kMaxPriorEntry ||
        p.mean.cwiseAbs().maxCoeff() > ijpf::filter::kMaxPriorEntry)
      std::abort();
  } catch (const ijpf::filter::PriorError& e) {
    ijpf::fuzz::check_message(e.what(), "fuzz.json");
  }
  return 0;
}
