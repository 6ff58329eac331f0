#include "ijpf/dynamixel/control_table.h"

#include <algorithm>

namespace ijpf::dynamixel {

const ServoModel& xm430_w350() {
  static const ServoModel m = [] {
    ServoModel s;
    s.name = "XM430-W350";
    s.protocol = Protocol::k2;
    s.model_number = 1020;
    s.counts_per_rev = 4096;
    s.max_count = 4095;
    s.max_speed_rad_s = 46.0 * 2 * 3.14159265358979 / 60;  // 46 rpm at 12 V
    s.velocity_unit_rpm = 0.229;
    s.model_number_entry = {0, 2};
    s.operating_mode = {11, 1};
    s.current_limit = {38, 2};
    s.max_position_limit = {48, 4};
    s.min_position_limit = {52, 4};
    s.torque_enable = {64, 1};
    s.hardware_error_status = {70, 1};
    s.goal_current = {102, 2};
    s.profile_velocity = {112, 4};
    s.goal_position = {116, 4};
    s.present_current = {126, 2};
    s.present_position = {132, 4};
    s.current_unit_a = 0.00269;
    s.torque_per_amp = 4.1 / 2.3;  // stall: 4.1 N m at 2.3 A, 12 V
    s.present_temperature = {146, 1};
    s.ram_start = 64;
    s.table_size = 228;
    return s;
  }();
  return m;
}

const ServoModel& mx28() {
  static const ServoModel m = [] {
    ServoModel s;
    s.name = "MX-28";
    s.protocol = Protocol::k1;
    s.model_number = 29;
    s.counts_per_rev = 4096;
    s.max_count = 4095;
    s.max_speed_rad_s = 55.0 * 2 * 3.14159265358979 / 60;  // 55 rpm at 12 V
    s.velocity_unit_rpm = 0.114;
    s.model_number_entry = {0, 2};
    s.cw_angle_limit = {6, 2};
    s.ccw_angle_limit = {8, 2};
    s.max_torque = {14, 2};
    s.torque_enable = {24, 1};
    s.goal_position = {30, 2};
    s.moving_speed = {32, 2};
    s.torque_limit = {34, 2};
    s.present_position = {36, 2};
    s.present_load = {40, 2};
    s.stall_torque_nm = 2.5;  // 12 V
    s.present_temperature = {43, 1};
    s.ram_start = 24;
    s.table_size = 74;
    return s;
  }();
  return m;
}

const ServoModel& rx28() {
  static const ServoModel m = [] {
    ServoModel s = mx28();
    s.name = "RX-28";
    s.model_number = 28;
    s.counts_per_rev = 1024 * 360.0 / 300.0;  // 0 to 1023 over 300 degrees
    s.max_count = 1023;
    s.max_speed_rad_s = 59.9 * 2 * 3.14159265358979 / 60;  // 0.167 s per 60 degrees at 12 V
    s.velocity_unit_rpm = 0.111;
    s.stall_torque_nm = 3.7;  // 12 V
    return s;
  }();
  return m;
}

Entry feedback_block(const ServoModel& m) {
  const Entry e = m.present_position;
  const Entry load = m.present_current.ok() ? m.present_current : m.present_load;
  if (!load.ok()) return e;
  const int first = std::min(e.address, load.address);
  const int end = std::max(e.address + e.size, load.address + load.size);
  return {static_cast<std::uint16_t>(first), static_cast<std::uint16_t>(end - first)};
}

const ServoModel* find_model(const std::string& name) {
  if (name == xm430_w350().name) return &xm430_w350();
  if (name == mx28().name) return &mx28();
  if (name == rx28().name) return &rx28();
  return nullptr;
}

std::string hardware_error_bits(std::uint8_t bits) {
  static const char* names[8] = {"input voltage", "bit 1", "overheating", "motor encoder", "electrical shock", "overload", "bit 6", "bit 7"};
  std::string s;
  for (int b = 0; b < 8; ++b)
    if (bits & (1u << b)) s += (s.empty() ? "" : ", ") + std::string(names[b]);
  return s.empty() ? "none" : s;
}

}  // namespace ijpf::dynamixel
