#include "ijpf/hal/hand.h"

namespace ijpf::hal {

const char* to_string(Status::Code c) {
  switch (c) {
    case Status::Code::kOk: return "ok";
    case Status::Code::kNotConfigured: return "not_configured";
    case Status::Code::kNotActive: return "not_active";
    case Status::Code::kBadInput: return "bad_input";
    case Status::Code::kFailed: return "failed";
    case Status::Code::kTimeout: return "timeout";
    case Status::Code::kHardwareError: return "hardware_error";
  }
  return "?";
}

}  // namespace ijpf::hal
