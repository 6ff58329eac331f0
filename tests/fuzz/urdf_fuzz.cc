// Hand and object descriptions (URDF through urdfdom, ijpf's extension through TinyXML): the
// first byte picks which; either a model or a HandModelError on one line naming the file.
#include "fuzz_util.h"
#include "ijpf/sim/hand_model.h"
#include "ijpf/sim/object_model.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string file = ijpf::fuzz::scratch(".urdf", data + 1, size - 1);
  try {
    if (data[0] & 1) ijpf::sim::load_object_model(file);
    else ijpf::sim::load_hand_model(file);
  } catch (const ijpf::sim::HandModelError& e) {
    ijpf::fuzz::check_message(e.what(), file);
  }
  return 0;
}
