#!/usr/bin/python3
"""openhand_node with backend dynamixel: Protocol 2.0 to four emulated XM430s on a pseudo-terminal
whose finger servos are the twin's (ijpf twin-server), the palm camera as its MJPEG stream. The
same trial (heart_small, seed 1) as the twin backend's test, so the same grasp: the encoders read
the counts the twin's own servos hold, and closing raises the loads. Then an experiment on the
hand (identification only) takes the bus and gives it back."""
import os
import shutil
import signal
import subprocess
import time
import atexit
import unittest

import rospkg
import rospy
import rostest
from geometry_msgs.msg import PoseStamped
from openhand_node.srv import MoveServos, ReadLoad, ReadServos, RunExperiment

FINGERS = (1, 2, 3)


class OnTheHand(unittest.TestCase):
    children = []

    @classmethod
    def start(cls, args):
        p = subprocess.Popen(args)
        cls.children.append(p)
        return p

    @classmethod
    def setUpClass(cls):
        atexit.register(cls.stop_children)  # also when setUpClass fails (no tearDownClass then)
        rospy.init_node('openhand_hand_test', anonymous=True)
        ijpf = rospy.get_param('~ijpf')
        cls.out = os.path.join(rospy.get_param('~out'), 'hand')
        shutil.rmtree(cls.out, ignore_errors=True)
        os.makedirs(cls.out)
        root = os.environ['IJPF_ROOT']
        link, calib = os.path.join(cls.out, 'model_o'), os.path.join(cls.out, 'palm.yaml')
        ready = os.path.join(cls.out, 'ready')
        cls.server = cls.start([ijpf, 'twin-server', os.path.join(root, 'scenarios', 'heart_small.yaml'),
                                       '--seed', '1', '--link', link, '--camera-port', '0',
                                       '--calibration-out', calib, '--ready-file', ready])
        deadline = time.time() + 120
        while time.time() < deadline and not os.path.exists(ready):  # the grasp first
            assert cls.server.poll() is None, 'twin-server exited'
            time.sleep(0.2)
        with open(ready) as f:
            url = dict(line.split(' ', 1) for line in f.read().splitlines())['camera']
        pkg = rospkg.RosPack().get_path('openhand_node')
        subprocess.run(['rosparam', 'load', os.path.join(pkg, 'param', 'model_o_xm430.yaml'), '/openhandNode'],
                       check=True)
        node = os.path.join(os.environ['CMAKE_PREFIX_PATH'].split(':')[0], 'lib', 'openhand_node', 'openhand_node')
        cls.node = cls.start([node, '__name:=openhandNode', '_servo_port:=' + link, '_camera:=' + url,
                                     '_calibration:=' + calib])
        rospy.wait_for_service('/openhand_node/read_servos', timeout=60)
        cls.read = rospy.ServiceProxy('/openhand_node/read_servos', ReadServos)
        cls.move = rospy.ServiceProxy('/openhand_node/move_servos', MoveServos)
        cls.load = rospy.ServiceProxy('/openhand_node/read_load', ReadLoad)
        cls.run_experiment = rospy.ServiceProxy('/ijpf/run_experiment', RunExperiment)

    @classmethod
    def stop_children(cls):
        for p in reversed(cls.children):  # the node first, then the server
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    p.kill()
        cls.children = []

    @classmethod
    def tearDownClass(cls):
        cls.stop_children()

    def test_1_servos_over_the_bus(self):
        r = self.read()
        self.assertEqual(r.enc[0], 512)  # the abduction held at 45 degrees
        for i in FINGERS:
            self.assertGreater(r.pos[i], 0.0)
            self.assertLess(r.pos[i], 1.0)
        load0 = self.load().load
        goal = list(r.pos)
        for i in FINGERS:
            goal[i] += 0.02
        self.assertEqual(self.move(goal).err, 0)
        self.assertEqual(self.move([0.5, 0.5]).err, 1)
        time.sleep(2.0)
        after, load1 = self.read(), self.load().load
        for i in FINGERS:
            self.assertGreater(after.pos[i], r.pos[i] + 0.005, (r.pos, after.pos))
            self.assertGreater(abs(load1[i]), abs(load0[i]) + 2.0, (load0, load1))
        pom = rospy.wait_for_message('/ijpf/pom', PoseStamped, timeout=10)
        self.assertGreater(pom.pose.position.z, 0.03)  # the tag above the palm camera

    def test_2_an_experiment_takes_the_bus_and_gives_it_back(self):
        e = self.run_experiment(scenario='heart_small', seed=1, identify_only=True, out=os.path.join(self.out, 'identify'))
        self.assertEqual(e.err, 0, e.message)
        self.assertEqual((e.jinv_rows, e.jinv_cols), (3, 3))
        self.assertTrue(os.path.exists(os.path.join(self.out, 'identify', 'jinv.json')))
        r = self.read()
        self.assertEqual(len(r.enc), 4)
        self.assertEqual(self.move(list(r.pos)).err, 0)  # the node has the hand again


if __name__ == '__main__':
    rostest.rosrun('openhand_node', 'openhand_hand', OnTheHand)
