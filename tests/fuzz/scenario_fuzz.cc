// The scenario loader with --set overrides: lines at the start of the input of the form
// "--set key=value" are overrides, the rest is the scenario's YAML. Whatever the input, the
// loader returns a scenario or throws ScenarioError with one line naming the file.
#include <string>
#include <vector>

#include "fuzz_util.h"
#include "ijpf/scenarios/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> sets;
  while (text.rfind("--set ", 0) == 0) {
    const std::size_t end = text.find('\n');
    sets.push_back(text.substr(6, end == std::string::npos ? std::string::npos : end - 6));
    text = end == std::string::npos ? "" : text.substr(end + 1);
  }
  const std::string file = ijpf::fuzz::scratch(".yaml", reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
  try {
    ijpf::scenarios::load_scenario(file, sets);
  } catch (const ijpf::scenarios::ScenarioError& e) {
    ijpf::fuzz::check_message(e.what(), file);
  }
  return 0;
}
