# openhand_node's parameters for a Model O, as its param/model_parameters.yaml block for XM servos
# gives them (servo order: abduction, right finger, left finger, thumb), and ijpf's own below.
# On the twin, the servo IDs, type and minimums are those of the hardware file named below: the
# node maps pos <-> encoder counts <-> the twin's actuator angles through it (docs/ros.md).
openhand_type: 'Model_O'
servo_ids: [1, 2, 3, 4]
servo_type: 'XM'
servo_port: '/dev/ttyUSB0'   # not used on the twin
direction: 1                 # read by openhand_node but not used by it; ignored here too
motor_offset: [0.0, 0.22, 0.13, 0.27]
abduction_limit: 1           # accepted; the abduction is held at the hardware file's hold_deg

# ijpf
backend: sim                 # sim: the Bullet twin, paced to the wall clock; dynamixel: the hand
scenario: heart_small        # the object grasped (and the trial's seed): a scenario file or a shipped name
hardware: hal/config/model_o_xm430.yaml
period_s: 0.02               # the control thread's period (s): goals written, servos read
camera_hz: 10                # palm camera images and the tracked POM (/ijpf/pom) per second; 0: none
experiment_speed: 1          # /ijpf/run_experiment on the twin: simulated s per wall s; 0: unpaced
