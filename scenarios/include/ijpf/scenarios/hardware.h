// Hardware files (YAML): one physical Model O on Dynamixel servos, its bus and its camera
// (hal/config/*.yaml). Validated key by key like scenarios: an unknown key or a bad value is a
// ScenarioError naming the file and the key. Command-line options override the file.
#pragma once

#include <optional>
#include <string>

#include "ijpf/dynamixel/dynamixel_hand.h"
#include "ijpf/scenarios/scenario.h"

namespace ijpf::scenarios {

struct HardwareOverrides {
  std::optional<std::string> port, camera, calibration;
  std::optional<int> baud;
};

dynamixel::HandConfig load_hardware(const std::string& path, const HardwareOverrides& overrides = {});

}  // namespace ijpf::scenarios
