# openhand_node's parameters for the lab's Model O on XM430 servos (its param/model_parameters.yaml
# block), and ijpf's own below. servo_ids must be the hardware file's IDs in openhand's order
# (abduction, right, left, thumb); motor_offset is openhand's motorMin: check both on your hand
# (docs/lab-guide.md), the node refuses to start when they disagree with the hardware file.
openhand_type: 'Model_O'
servo_ids: [1, 2, 3, 4]
servo_type: 'XM'
servo_port: '/dev/ttyUSB0'
direction: 1
motor_offset: [0.0, 0.22, 0.13, 0.27]
abduction_limit: 1

# ijpf
backend: dynamixel
scenario: heart_small        # the object in the hand: its tag and POM, for /ijpf/pom and experiments
hardware: hal/config/model_o_xm430.yaml   # IDs, directions, open counts, limits, the camera
period_s: 0.05               # one SyncWrite and one SyncRead per period
camera_hz: 10
experiment_speed: 0          # unused on the hand: it runs in real time
