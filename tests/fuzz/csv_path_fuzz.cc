// CSV paths: waypoints (finite, at most 200,000) or a PathError on one line naming the file.
#include <cstdlib>

#include "fuzz_util.h"
#include "ijpf/control/path.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string file = ijpf::fuzz::scratch(".csv", data, size);
  try {
    const ijpf::control::Path path = ijpf::control::csv_path(file);
    if (path.size() < 2 || path.size() > ijpf::control::kMaxWaypoints) std::abort();
    for (const auto& p : path)
      if (!p.allFinite()) std::abort();
  } catch (const ijpf::control::PathError& e) {
    ijpf::fuzz::check_message(e.what(), file);
  }
  return 0;
}
