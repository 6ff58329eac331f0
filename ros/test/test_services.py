#!/usr/bin/python3
"""openhand_node's services on the twin, called the way lab code calls openhand_node (rospy
ServiceProxy on /openhand_node/...). The expected MD5s are those of grablab/openhand_node's
generated types; the expected motion is physics: fingers pressed further onto a held object
pull their tendons harder."""
import math
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import CameraInfo, Image, JointState
from openhand_node.srv import (HoldServos, MoveServos, OperatingMode, ReadCurrent, ReadLoad,
                               ReadServos, ReadTemperature, TorqueServos)

SERVICES = {
    'move_servos': MoveServos, 'read_servos': ReadServos, 'torque_servos': TorqueServos,
    'set_operating_mode': OperatingMode, 'hold_servos': HoldServos, 'read_load': ReadLoad,
    'read_current': ReadCurrent, 'read_temperature': ReadTemperature,
}
# grablab/openhand_node's service types (its srv/ at 9770c34), MD5 of each canonical text.
OPENHAND_MD5 = {
    MoveServos: '183031e0becb89936a926d61b84a7478', ReadServos: '662e32bfc46f37715bb1455cf7d299a9',
    TorqueServos: '5ef27f5b23c316f62d99934009982e26', OperatingMode: 'de2e40c8f82c8a51269f155066572b24',
    HoldServos: '9012ec588f6488638f420162efc2fcb2', ReadLoad: '484bc5de2725aa512e1b0578d3e540c4',
    ReadCurrent: '640c8d4d28b8ccb823cd749d0957df5a', ReadTemperature: '52444e69c3eaa80dd939a5bad6dbe319',
}
FINGERS = (1, 2, 3)  # right, left, thumb in openhand's order (0 is the abduction)


class OpenHandServices(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('openhand_client_test', anonymous=True)
        for name in SERVICES:
            rospy.wait_for_service('/openhand_node/' + name, timeout=180)  # the twin grasps first
        cls.p = {name: rospy.ServiceProxy('/openhand_node/' + name, t) for name, t in SERVICES.items()}

    def read(self):
        return self.p['read_servos']()

    def settle(self, seconds=1.0):
        time.sleep(seconds)

    def test_0_types_are_openhand_nodes(self):
        for t, md5 in OPENHAND_MD5.items():
            self.assertEqual(t._md5sum, md5, t._type)
            # and the node's server agrees (rospy checks the MD5 on connecting)
        for name, proxy in self.p.items():
            proxy.wait_for_service(timeout=5)

    def test_0_topics(self):
        js = rospy.wait_for_message('/joint_states', JointState, timeout=10)
        self.assertEqual(js.name[:4], ['abduction_servo', 'right_servo', 'left_servo', 'thumb_servo'])
        self.assertGreater(len(js.name), 4)  # and the twin's revolute joints, by their URDF names
        self.assertEqual(len(js.position), len(js.name))
        self.assertAlmostEqual(js.position[0], math.pi / 4, places=6)  # the abduction held at 45 degrees
        pom = rospy.wait_for_message('/ijpf/pom', PoseStamped, timeout=10)
        self.assertEqual(pom.header.frame_id, 'palm_camera_optical')
        self.assertGreater(pom.pose.position.z, 0.03)  # the tag above the palm camera, a few cm out
        self.assertLess(pom.pose.position.z, 0.2)
        img = rospy.wait_for_message('/ijpf/palm_camera/image_raw', Image, timeout=10)
        info = rospy.wait_for_message('/ijpf/palm_camera/camera_info', CameraInfo, timeout=10)
        self.assertEqual((img.width, img.height, img.encoding), (640, 480, 'bgr8'))
        self.assertEqual(len(img.data), 640 * 480 * 3)
        self.assertEqual((info.width, info.height), (640, 480))
        self.assertGreater(info.K[0], 0)
        self.assertAlmostEqual(info.K[2], (640 - 1) / 2, delta=1.0)  # the rendered camera's centre

    def test_1_reads_four_servos(self):
        r = self.read()
        self.assertEqual(len(r.pos), 4)
        self.assertEqual(len(r.enc), 4)
        self.assertEqual(len(r.ref), 4)
        # The grasp: each finger closed onto the object, within openhand's [0, 1] travel.
        for i in FINGERS:
            self.assertGreater(r.pos[i], 0.0, r)
            self.assertLess(r.pos[i], 1.0, r)
            self.assertAlmostEqual(r.ref[i], r.pos[i], delta=0.01)  # ref starts where the servo is
        load = self.p['read_load']().load
        self.assertEqual(len(load), 4)
        for i in FINGERS:  # the grasp holds with tension on every tendon
            self.assertGreater(abs(load[i]), 5.0, load)
        self.assertEqual(len(self.p['read_current']().curr), 4)
        self.assertEqual(len(self.p['read_temperature']().temp), 4)

    def test_2_bad_requests_set_err_and_move_nothing(self):
        before = self.read()
        for pos in ([0.5, 0.5], [], [0.1, 0.2, 0.3, 0.4, 0.5], [float('nan')] * 4,
                    [before.pos[0], before.pos[1], float('inf'), before.pos[3]],
                    [before.pos[0], 1.2, before.pos[2], before.pos[3]], [-0.1], [1.01]):
            self.assertEqual(self.p['move_servos'](pos).err, 1, pos)
        self.settle(0.5)
        after = self.read()
        self.assertEqual(list(after.ref), list(before.ref))
        for i in FINGERS:
            self.assertLessEqual(abs(after.enc[i] - before.enc[i]), 2, (before.enc, after.enc))
        # torque control is not offered: err, as openhand_node's torque_servos always answers
        self.assertEqual(self.p['torque_servos']([1], [0.2]).err, 1)
        self.assertEqual(self.p['set_operating_mode']([False], [1]).err, 1)
        self.assertEqual(self.p['set_operating_mode']([True, True], [1, 2]).err, 0)

    def test_3_fingers_close_on_the_object(self):
        before = self.read()
        load0 = self.p['read_load']().load
        goal = list(before.pos)
        for i in FINGERS:
            goal[i] = before.pos[i] + 0.02  # about 57 counts further closed
        self.assertEqual(self.p['move_servos'](goal).err, 0)
        self.settle(1.5)
        after = self.read()
        load1 = self.p['read_load']().load
        self.assertEqual([round(v, 4) for v in after.ref], [round(v, 4) for v in goal])
        for i in FINGERS:
            # the servo went toward its goal (held back by the object, not past it)
            self.assertGreater(after.pos[i], before.pos[i] + 0.005, (before.pos, after.pos))
            self.assertLess(after.pos[i], goal[i] + 0.002, (goal, after.pos))
            # and the tendon pulls harder: the fingers press on the object
            self.assertGreater(abs(load1[i]), abs(load0[i]) + 2.0, (load0, load1))
        # the abduction stays held
        self.assertEqual(after.enc[0], before.enc[0])

    def test_4_one_value_moves_every_servo(self):
        before = self.read()
        a = max(before.pos[i] for i in FINGERS)  # the most closed finger's position, for all
        self.assertEqual(self.p['move_servos']([a]).err, 0)
        self.settle(1.5)
        after = self.read()
        self.assertEqual(list(after.ref), [a] * 4)
        lowest = min(FINGERS, key=lambda i: before.pos[i])
        self.assertGreater(after.pos[lowest], before.pos[lowest] + 0.01, (before.pos, after.pos))
        self.assertEqual(after.enc[0], before.enc[0])  # the abduction's value is kept as ref only


if __name__ == '__main__':
    rostest.rosrun('openhand_node', 'openhand_services', OpenHandServices)
