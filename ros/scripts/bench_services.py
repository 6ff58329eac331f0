#!/usr/bin/python3
"""openhand_node's service round trips and topic rates, on whatever node is running (BENCHMARKS.md):

    roslaunch openhand_node twin.launch &
    rosrun openhand_node bench_services.py [--calls 500] [--seconds 10]

Prints one JSON line: the median and 95th percentile of read_servos, read_load and move_servos
(to where the servos are: no motion) round trips in ms, and the rates of /joint_states and
/ijpf/pom over --seconds of wall time."""
import argparse
import json
import sys
import time

import rospy
from geometry_msgs.msg import PoseStamped
from openhand_node.srv import MoveServos, ReadLoad, ReadServos
from sensor_msgs.msg import JointState


def percentiles(xs):
    xs = sorted(xs)
    return {'median_ms': round(1e3 * xs[len(xs) // 2], 3), 'p95_ms': round(1e3 * xs[int(0.95 * (len(xs) - 1))], 3)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--calls', type=int, default=500)
    ap.add_argument('--seconds', type=float, default=10.0)
    args = ap.parse_args(rospy.myargv()[1:])
    rospy.init_node('openhand_bench', anonymous=True)
    try:
        rospy.wait_for_service('/openhand_node/read_servos', timeout=120)
    except rospy.ROSException:
        sys.exit('bench_services.py: no /openhand_node/read_servos within 120 s: is openhand_node running?')
    read = rospy.ServiceProxy('/openhand_node/read_servos', ReadServos, persistent=False)
    load = rospy.ServiceProxy('/openhand_node/read_load', ReadLoad)
    move = rospy.ServiceProxy('/openhand_node/move_servos', MoveServos)
    out = {'calls': args.calls}
    here = list(read().ref)
    for name, call in (('read_servos', read), ('read_load', load), ('move_servos', lambda: move(here))):
        ts = []
        for _ in range(args.calls):
            t = time.perf_counter()
            call()
            ts.append(time.perf_counter() - t)
        out[name] = percentiles(ts)
        print(f'{name}: {out[name]}', file=sys.stderr)
    counts = {'/joint_states': 0, '/ijpf/pom': 0}

    def counter(topic):
        return lambda _msg: counts.__setitem__(topic, counts[topic] + 1)

    subs = [rospy.Subscriber('/joint_states', JointState, counter('/joint_states')),
            rospy.Subscriber('/ijpf/pom', PoseStamped, counter('/ijpf/pom'))]
    time.sleep(1.0)  # connected
    for k in counts:
        counts[k] = 0
    time.sleep(args.seconds)
    out['rates_hz'] = {k: round(v / args.seconds, 2) for k, v in counts.items()}
    for s in subs:
        s.unregister()
    print(json.dumps(out))


if __name__ == '__main__':
    main()
