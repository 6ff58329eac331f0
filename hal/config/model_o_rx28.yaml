# A Yale OpenHand Model O on RX-28 servos (Protocol 1.0; the hand's RX28-MX28 variant), as ijpf
# drives it. Lab guide: docs/lab-guide.md. The RX-28 has 10-bit positions, 0 to 1023 over 300
# degrees, so the counts here are openhand_node's Model O defaults on that scale (motorMin
# [0.0, 0.22, 0.13, 0.27] of 1023; mirrored for direction -1); max_rad is max_close 0.7 of the
# travel from motorMin to the end of the 300 degrees [EST]. Check each on your hand.
servo_model: RX-28
port: /dev/ttyUSB0
baud: 57600               # RX-28 register 4 = 34 (2 Mbps / (34 + 1) = 57142, within 1% of 57600)
bus: {timeout_ms: 20, retries: 2}
abduction: {id: 1, direction: 1, zero_count: 0, hold_deg: 45}
fingers:
  - {name: thumb, id: 4, direction: 1, open_count: 276, max_rad: 2.67}
  - {name: right, id: 2, direction: 1, open_count: 225, max_rad: 2.85}
  - {name: left, id: 3, direction: -1, open_count: 890, max_rad: 3.18}
limits:
  torque_limit: 0.4         # Torque Limit as a fraction of Max Torque (openhand_node's max_torque)
  profile_velocity_rpm: 20  # Moving Speed (0.111 rpm per unit); 0 = as fast as the servo goes
camera:
  source: "0"
  calibration: hal/config/c920_640x480_nominal.yaml
  fps: 30
