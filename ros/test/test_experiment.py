#!/usr/bin/python3
"""/ijpf/run_experiment on the twin: the small heart with seed 1 gives the metrics `ijpf run`
gives for that seed (the same trial, the same code, one machine), and a bag recorded during it
holds the tracked POM and the joint states, one message per sample of the loop: one per control
period while the path is followed, paced to the wall clock."""
import json
import os
import shutil
import signal
import subprocess
import time
import unittest

import rosbag
import rosgraph
import rospy
import rostest
from geometry_msgs.msg import Point
from openhand_node.srv import RunExperiment

# Metrics that are wall-clock times, which differ from run to run.
TIMING = {('wall_time_s',), ('identification', 'filter_hz')}


def without_timing(m):
    m = json.loads(json.dumps(m))
    for path in TIMING:
        d = m
        for k in path[:-1]:
            d = d.get(k, {})
        d.pop(path[-1], None)
    return m


class Experiment(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('openhand_experiment_test', anonymous=True)
        rospy.wait_for_service('/ijpf/run_experiment', timeout=180)  # the node's twin grasps first

    def test_small_heart_matches_ijpf_run_and_is_bagged(self):
        ijpf = rospy.get_param('~ijpf')
        out = rospy.get_param('~out')
        root = os.environ['IJPF_ROOT']
        shutil.rmtree(out, ignore_errors=True)
        os.makedirs(out)

        bag_path = os.path.join(out, 'heart.bag')
        rec = subprocess.Popen(['rosbag', 'record', '-O', bag_path, '/ijpf/pom', '/joint_states',
                                '__name:=ijpf_test_bag'])
        master = rosgraph.Master('/openhand_experiment_test')
        deadline = time.time() + 30
        while time.time() < deadline:  # until the recorder is subscribed to both topics
            subs = dict(master.getSystemState()[1])
            if all('/ijpf_test_bag' in subs.get(t, []) for t in ('/ijpf/pom', '/joint_states')):
                break
            time.sleep(0.2)
        else:
            self.fail('rosbag record did not subscribe')
        time.sleep(1.0)

        run = rospy.ServiceProxy('/ijpf/run_experiment', RunExperiment)
        t_call = rospy.Time.now()
        r = run(scenario='heart_small', seed=1, out=os.path.join(out, 'ros-heart'))
        t_done = rospy.Time.now()
        rec.send_signal(signal.SIGINT)
        rec.wait(timeout=60)
        self.assertEqual(r.err, 0, r.message)
        self.assertEqual(r.exit_code, 0, r.message)
        self.assertEqual((r.jinv_rows, r.jinv_cols), (3, 3))
        self.assertTrue(all(abs(v) < 1e6 and v == v for v in r.jinv))
        ros_metrics = json.loads(r.metrics_json)
        with open(os.path.join(out, 'ros-heart', 'metrics.json')) as f:
            self.assertEqual(json.load(f), ros_metrics)

        # `ijpf run`, the same scenario and seed, with whole frames as the node reads them (its
        # image topic shows them; without a video `ijpf run` would render the tracker's window only).
        cli_out = os.path.join(out, 'cli-heart')
        subprocess.run([ijpf, 'run', os.path.join(root, 'scenarios', 'heart_small.yaml'), '--seed', '1',
                        '--no-video', '--whole-frames', '--out', cli_out], check=True, timeout=300)
        with open(os.path.join(cli_out, 'metrics.json')) as f:
            cli_metrics = json.load(f)
        self.assertEqual(without_timing(ros_metrics), without_timing(cli_metrics))

        # The bag: the experiment's messages.
        joints, poms = [], []
        with rosbag.Bag(bag_path) as bag:
            for topic, msg, _ in bag.read_messages(topics=['/ijpf/pom', '/joint_states']):
                if t_call < msg.header.stamp < t_done:
                    (poms if topic == '/ijpf/pom' else joints).append(msg)
        # The node's control thread publishes too, until it pauses and once it resumes, with the
        # twin's joints beside the actuators; the experiment's samples carry the four actuators,
        # each followed at once by its POM.
        joints = [m for m in joints if len(m.name) == 4]
        first, last = joints[0].header.stamp, joints[-1].header.stamp + rospy.Duration(0.005)
        poms = [m for m in poms if first <= m.header.stamp <= last]
        frames = ros_metrics['tracking']['frames']
        tracked = frames - ros_metrics['tracking']['lost_frames']
        self.assertEqual(len(joints), frames)   # one per sample of the loop
        self.assertEqual(len(poms), tracked)    # one per sample the tag was tracked in
        self.assertEqual(joints[0].name, ['abduction_servo', 'right_servo', 'left_servo', 'thumb_servo'])
        self.assertEqual(poms[0].header.frame_id, 'palm_camera_optical')
        # Following: one sample per control period, on the wall clock.
        period = 0.12  # heart_small.yaml's control.period_s
        steps = ros_metrics['control_steps']
        follow = joints[-steps:]
        gaps = sorted((b.header.stamp - a.header.stamp).to_sec() for a, b in zip(follow, follow[1:]))
        median = gaps[len(gaps) // 2]
        self.assertAlmostEqual(median, period, delta=0.15 * period)
        span = (follow[-1].header.stamp - follow[0].header.stamp).to_sec()
        self.assertGreater(span, 0.8 * (steps - 1) * period)  # paced, not run flat out
        # the POM moved along the heart (5.4 x 5.2 mm)
        xs = [p.pose.position.x for p in poms]
        ys = [p.pose.position.y for p in poms]
        self.assertGreater(max(xs) - min(xs), 4e-3)
        self.assertGreater(max(ys) - min(ys), 4e-3)

    def test_a_path_given_in_the_request(self):
        # Two 2 mm strokes (mm from the start; the shape is centred on it as the scenario says).
        run = rospy.ServiceProxy('/ijpf/run_experiment', RunExperiment)
        out = os.path.join(rospy.get_param('~out'), 'ros-path')
        shutil.rmtree(out, ignore_errors=True)
        pts = [Point(0, 0, 0), Point(2, 0, 0), Point(2, 2, 0)]
        r = run(scenario='heart_small', seed=1, path=pts, out=out)
        self.assertEqual(r.err, 0, r.message)
        self.assertEqual(r.exit_code, 0, r.message)
        m = json.loads(r.metrics_json)
        self.assertEqual(m['waypoint_error_mm']['count'], 3)  # the request's own points
        spacing = m['waypoint_spacing_mm']
        self.assertEqual(m['waypoints_total'], round(4.0 / spacing) + 1)  # 4 mm of path at that spacing
        self.assertEqual(m['waypoints_reached'], m['waypoints_total'])
        # a bad one: refused before anything runs, named
        bad = run(scenario='no_such_scenario', seed=1)
        self.assertEqual(bad.err, 1)
        self.assertIn('no_such_scenario', bad.message)


if __name__ == '__main__':
    rostest.rosrun('openhand_node', 'openhand_experiment', Experiment)
