# A Yale OpenHand Model O on XM430-W350 servos (Protocol 2.0), as ijpf drives it.
# Lab guide: docs/lab-guide.md. Every value here is a starting point taken from openhand_node's
# Model O defaults (motorDir [1, 1, -1, 1], motorMin [0.0, 0.22, 0.13, 0.27], servo order
# [abduction, right, left, thumb], IDs 1 to 4); check each on your hand before a run.
servo_model: XM430-W350
port: /dev/ttyUSB0        # or the udev link /dev/model_o of the lab guide
baud: 57600               # the XM430's factory rate (register 8 = 1); 1000000 once set (register 8 = 3)
bus:
  timeout_ms: 20          # for the replies of one instruction, beyond their bytes' time at the baud
  retries: 2              # further attempts after a timeout or a corrupt reply
# The abduction servo is held at hold_deg during manipulation (the paper: 45 degrees).
# zero_count is the encoder count of 0 degrees (lateral pinch); 90 degrees is 1024 counts on.
abduction: {id: 1, direction: 1, zero_count: 0, hold_deg: 45}
# The finger actuators in the order of the actuator vector u (thumb, right, left).
# u = direction * (count - open_count) * 2 pi / 4096 rad: 0 with the finger open, growing as it
# closes. open_count = 4095 * motorMin (mirrored, 4095 * (1 - motorMin), for direction -1);
# max_rad = openhand's max_close 0.7 of the travel from motorMin to the end of the turn [EST].
fingers:
  - {name: thumb, id: 4, direction: 1, open_count: 1106, max_rad: 3.21}
  - {name: right, id: 2, direction: 1, open_count: 901, max_rad: 3.43}
  - {name: left, id: 3, direction: -1, open_count: 3563, max_rad: 3.83}
limits:
  # Current Limit and Goal Current, written with torque off, in current-based position mode:
  # it caps the tendon force. openhand_node's max_torque 0.4 is 0.4 x 648 units x 2.69 mA.
  # For the first power-on use about 150 mA (docs/lab-guide.md).
  current_ma: 700
  profile_velocity_rpm: 20  # how fast a goal is approached; 0 = as fast as the servo goes
camera:
  source: "0"             # a device index (/dev/video0), a path (/dev/video2, a video file) or a URL
  calibration: hal/config/c920_640x480_nominal.yaml   # replace with your camera's calibration
  fps: 30                 # frames/s (the C920 at 640 x 480); frames further apart than 1.5 periods count as gaps
