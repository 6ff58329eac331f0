// OpenCV calibration files (YAML or XML, by the first byte): intrinsics or std::invalid_argument
// on one line naming the file.
#include <stdexcept>

#include "fuzz_util.h"
#include "ijpf/hal/camera.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string file = ijpf::fuzz::scratch(data[0] & 1 ? ".xml" : ".yaml", data + 1, size - 1);
  try {
    ijpf::hal::load_calibration(file);
  } catch (const std::invalid_argument& e) {
    ijpf::fuzz::check_message(e.what(), file);
  }
  return 0;
}
