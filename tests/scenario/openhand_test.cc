// openhand_node's normalised servo positions (issue 18), as grablab/openhand_node's hands.py
// computes them for a Model O (moveMotor, readMotor: motorMin, max_close 0.7, adduct_amount
// 0.37, motorDir [1, 1, -1, 1], max_encoder 4095 or 1023), carried to the HAL's actuator angles
// through the hardware file (unit: no ROS, no twin).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "ijpf/scenarios/hardware.h"
#include "ijpf/scenarios/openhand.h"

namespace ijpf::scenarios {
namespace {

const std::string kXm = IJPF_SOURCE_DIR "/hal/config/model_o_xm430.yaml";
const std::string kRx = IJPF_SOURCE_DIR "/hal/config/model_o_rx28.yaml";

OpenHandParams model_o(const std::string& type) {
  OpenHandParams p;
  p.servo_ids = {1, 2, 3, 4};
  p.servo_type = type;
  p.motor_offset = {0.0, 0.22, 0.13, 0.27};  // openhand_node's Model_O.motorMin
  return p;
}

TEST(OpenHandMap, EncoderCountsAreOpenhandNodesForEachServoAndDirection) {
  const OpenHandMap m(model_o("XM"), load_hardware(kXm));
  EXPECT_EQ(m.max_enc(), 4095);
  // right (+1): int(4095 * (0.22 + a * 0.7)); left (-1): int(4095 * (0.83 - a * 0.7));
  // thumb (+1): int(4095 * (0.27 + a * 0.7)).
  EXPECT_EQ(m.count_of(1, 0.0), 900);   // 900.9
  EXPECT_EQ(m.count_of(1, 0.5), 2334);  // 2334.15
  EXPECT_EQ(m.count_of(1, 1.0), 3767);  // 3767.4
  EXPECT_EQ(m.count_of(2, 0.0), 3398);  // 3398.85
  EXPECT_EQ(m.count_of(2, 0.5), 1965);  // 1965.6
  EXPECT_EQ(m.count_of(2, 1.0), 532);   // 532.35
  EXPECT_EQ(m.count_of(3, 0.25), 1822); // 1822.275
  // readMotor, unclamped: a count past the closed end reads above 1.
  EXPECT_NEAR(m.normalised(1, 2334), (2334 / 4095.0 - 0.22) / 0.7, 1e-12);
  EXPECT_NEAR(m.normalised(2, 1965), (0.83 - 1965 / 4095.0) / 0.7, 1e-12);
  EXPECT_GT(m.normalised(3, 4095), 1.0);
  // The abduction: held at the hardware file's 45 degrees, 512 counts from its zero.
  EXPECT_EQ(m.abduction_count(), 512);
  EXPECT_NEAR(m.normalised(0, 512), (512 / 4095.0) / 0.37, 1e-12);
  EXPECT_NEAR(m.abduction_rad(), M_PI / 4, 1e-12);
}

TEST(OpenHandMap, CountsBecomeTheHardwareFilesActuatorAngles) {
  const OpenHandMap m(model_o("XM"), load_hardware(kXm));
  // The file's order is thumb, right, left: u = direction * (count - open_count) * 2 pi / 4096.
  EXPECT_EQ(m.actuator(0), -1);
  EXPECT_EQ(m.actuator(1), 1);
  EXPECT_EQ(m.actuator(2), 2);
  EXPECT_EQ(m.actuator(3), 0);
  EXPECT_NEAR(m.rad_of_count(1, 2334), (2334 - 901) * 2 * M_PI / 4096, 1e-12);
  EXPECT_NEAR(m.rad_of_count(2, 1965), -(1965 - 3563) * 2 * M_PI / 4096, 1e-12);
  for (int servo = 1; servo < 4; ++servo)
    for (std::int64_t c : {600, 1500, 3000}) EXPECT_EQ(m.count_of_rad(servo, m.rad_of_count(servo, c)), c);
}

TEST(OpenHandMap, RxServosHave1023CountsOver300Degrees) {
  const OpenHandMap m(model_o("RX"), load_hardware(kRx));
  EXPECT_EQ(m.max_enc(), 1023);
  EXPECT_EQ(m.count_of(1, 0.5), 583);  // int(1023 * 0.57) = int(583.11)
  // 45 degrees at 1024 counts per 300 degrees: 153.6, rounded.
  EXPECT_EQ(m.abduction_count(), 154);
}

TEST(OpenHandMap, ParametersThatDisagreeWithTheHardwareFileAreRefusedByName) {
  const dynamixel::HandConfig hw = load_hardware(kXm);
  auto refused = [&](OpenHandParams p, const std::string& says) {
    try {
      OpenHandMap m(p, hw);
      ADD_FAILURE() << "accepted; expected an error saying " << says;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  OpenHandParams p = model_o("XM");
  p.openhand_type = "Model_T42";
  refused(p, "openhand_type");
  refused(model_o("RX"), "servo_type");
  p = model_o("XM");
  p.servo_ids = {2, 1, 3, 4};  // openhand's RX block order, not this file's
  refused(p, "servo_ids[0]");
  p.servo_ids = {1, 2, 3};
  refused(p, "servo_ids");
  p = model_o("XM");
  p.motor_offset = {0.0, 0.22, 0.13};
  refused(p, "motor_offset");
  p.motor_offset = {0.0, 0.22, 0.5, 0.27};  // 0.5 + 0.7 is past the turn
  refused(p, "motor_offset[2]");
  p.motor_offset = {0.0, NAN, 0.13, 0.27};
  refused(p, "motor_offset[1]");
}

}  // namespace
}  // namespace ijpf::scenarios
