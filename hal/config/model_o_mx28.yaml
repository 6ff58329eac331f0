# A Yale OpenHand Model O on MX-28 servos (Protocol 1.0), as ijpf drives it (RX-28 servos:
# model_o_rx28.yaml). Lab guide: docs/lab-guide.md; the values are openhand_node's Model O
# defaults, as in model_o_xm430.yaml: check each on your hand.
servo_model: MX-28
port: /dev/ttyUSB0
baud: 57600               # MX-28 register 4 = 34 (2 Mbps / (34 + 1))
bus: {timeout_ms: 20, retries: 2}
abduction: {id: 1, direction: 1, zero_count: 0, hold_deg: 45}
fingers:
  - {name: thumb, id: 4, direction: 1, open_count: 1106, max_rad: 3.21}
  - {name: right, id: 2, direction: 1, open_count: 901, max_rad: 3.43}
  - {name: left, id: 3, direction: -1, open_count: 3563, max_rad: 3.83}
limits:
  torque_limit: 0.4       # Torque Limit as a fraction of Max Torque (openhand_node's max_torque)
  profile_velocity_rpm: 20  # Moving Speed (0.114 rpm per unit); 0 = as fast as the servo goes
camera:
  source: "0"
  calibration: hal/config/c920_640x480_nominal.yaml
  fps: 30
