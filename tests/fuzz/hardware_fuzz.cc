// Hardware files: a hand configuration or a ScenarioError on one line naming the file.
#include "fuzz_util.h"
#include "ijpf/scenarios/hardware.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string file = ijpf::fuzz::scratch(".yaml", data, size);
  try {
    ijpf::scenarios::load_hardware(file);
  } catch (const ijpf::scenarios::ScenarioError& e) {
    // A check of the configuration (not the file's text) may name the key only.
    ijpf::fuzz::check_message(e.what(), "");
  }
  return 0;
}
