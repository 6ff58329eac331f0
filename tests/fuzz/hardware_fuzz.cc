// Hardware files: a hand configuration or a ScenarioError on one line naming the file.
#include "fuzz_util.h"
#include "ijpf/scenarios/hardware.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string file = ijpf::fuzz::scratch(".yaml", data, size);
  try {
    ijpf::scenarios::load_hardware(file);
  } catch (const ijpf::scenarios::ScenarioError& e) {
    ijpf::fuzz::check_message(e.what(), file);
  }
  return 0;
}
