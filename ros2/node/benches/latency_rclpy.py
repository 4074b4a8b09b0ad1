"""End-to-end latency of `kobuki-navigator-node` with rclpy over Fast DDS as the robot: the
protocol of `cargo bench -p ros2-node --bench latency` (which plays the robot with
ros2-client), so that the two robots' figures stand side by side.

    target/venv/bin/python ros2/node/benches/latency_rclpy.py [--trials N]

The robot: a unicycle driven by the node's Twist, odometry at 50 Hz, a clear 360-beam scan at
10 Hz, the goal far ahead. Once the command is steady it publishes one scan with a wall 0.45 m
ahead, and measures from that publication to the first Twist slower by more than 1 mm/s, its
phase against the node's timer walked over the period. The node runs at 20 Hz and at 200 Hz,
and at 20 Hz once more with `--record`, for the recording's cost in its tick.
"""

import argparse
import math
import os
import pathlib
import signal
import subprocess
import sys
import tempfile
import time

import rclpy
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Int32

ROOT = pathlib.Path(__file__).resolve().parents[3]
NODE = ROOT / "target" / "release" / "kobuki-navigator-node"
sys.path.insert(0, str(ROOT / "tests" / "python"))
from packaged import NAVIGATOR as FMU  # noqa: E402 (the FMU's path, once)


def wall(k):
    a = -math.pi + k * 2 * math.pi / 360
    return 0.45 / math.cos(a) if abs(a) < math.radians(40) else math.inf


class Robot:
    def __init__(self, node):
        self.node = node
        self.x = self.y = self.th = 0.0
        self.last = time.monotonic()
        self.cmd = None  # (v, w, received at)
        self.status = None
        self.scan_pub = node.create_publisher(LaserScan, "/scan", qos_profile_sensor_data)
        self.odom_pub = node.create_publisher(Odometry, "/odom", qos_profile_sensor_data)
        self.goal_pub = node.create_publisher(PoseStamped, "/goal_pose", QoSProfile(depth=10))
        node.create_subscription(Twist, "/cmd_vel", self.on_twist, 10)
        node.create_subscription(Int32, "/navigator/status", lambda m: setattr(self, "status", m.data), 10)
        self.next_odom = self.next_scan = self.next_goal = time.monotonic()

    def on_twist(self, m):
        self.cmd = (m.linear.x, m.angular.z, time.monotonic())

    def advance(self):
        now = time.monotonic()
        dt, self.last = now - self.last, now
        v, w = self.cmd[:2] if self.cmd else (0.0, 0.0)
        self.x += v * dt * math.cos(self.th)
        self.y += v * dt * math.sin(self.th)
        self.th += w * dt

    def scan(self, rng):
        s = LaserScan()
        s.header.stamp = self.node.get_clock().now().to_msg()
        s.header.frame_id = "laser"
        s.angle_min, s.angle_increment = -math.pi, 2 * math.pi / 360
        s.angle_max = s.angle_min + 359 * s.angle_increment
        s.range_min, s.range_max = 0.15, 12.0
        s.ranges = [rng(k) for k in range(360)]
        self.scan_pub.publish(s)

    def feed(self, goal):
        self.advance()
        now = time.monotonic()
        if now >= self.next_odom:
            self.next_odom = now + 0.02
            o = Odometry()
            o.header.stamp = self.node.get_clock().now().to_msg()
            o.header.frame_id = "odom"
            o.pose.pose.position.x, o.pose.pose.position.y = self.x, self.y
            o.pose.pose.orientation.z, o.pose.pose.orientation.w = math.sin(self.th / 2), math.cos(self.th / 2)
            self.odom_pub.publish(o)
        if now >= self.next_scan:
            self.next_scan = now + 0.1
            self.scan(lambda k: math.inf)
        if goal and now >= self.next_goal:
            self.next_goal = now + 0.3
            g = PoseStamped()
            g.header.frame_id = "odom"
            g.pose.position.x = 50.0
            g.pose.orientation.w = 1.0
            self.goal_pub.publish(g)


def stats(xs):
    xs = sorted(xs)
    q = lambda p: xs[round((len(xs) - 1) * p)]  # noqa: E731
    return (f"n {len(xs):3}  mean {sum(xs) / len(xs) * 1e3:6.2f} ms  median {q(0.5) * 1e3:6.2f} ms  "
            f"p95 {q(0.95) * 1e3:6.2f} ms  max {q(1.0) * 1e3:6.2f} ms")


def run(rate, domain, trials, log_dir, extra=()):
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    ex = SingleThreadedExecutor(context=ctx)
    node = Node("kobuki", context=ctx)
    ex.add_node(node)
    robot = Robot(node)
    log = pathlib.Path(log_dir) / f"node-{domain}.log"
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_DISTRO="jazzy")
    with open(log, "wb") as err:
        proc = subprocess.Popen([str(NODE), "--fmu", str(FMU), "--rate", str(rate), *extra], env=env,
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err)
    try:
        def wait_for(cond, timeout, goal=False, feed=True):
            end = time.monotonic() + timeout
            while time.monotonic() < end:
                if feed:
                    robot.feed(goal)
                else:
                    robot.advance()
                ex.spin_once(timeout_sec=0.001)
                if cond():
                    return True
            return False

        steady = lambda: robot.status == 0 and robot.cmd is not None and robot.cmd[0] > 0.2  # noqa: E731
        if not wait_for(steady, 20, goal=True):
            raise SystemExit(f"the node never drove\n{log.read_text()}")
        period = 1.0 / rate
        lat = []
        for k in range(trials):
            if not wait_for(steady, 5):
                raise SystemExit("not steady again")
            wait_for(lambda: False, 0.3)
            end = time.monotonic() + period * ((k * 7) % 10) / 10
            while time.monotonic() < end:
                pass
            ex.spin_once(timeout_sec=0)
            v0 = robot.cmd[0]
            robot.scan(wall)
            sent = time.monotonic()
            robot.next_scan = sent + 0.1
            if not wait_for(lambda: robot.cmd[2] > sent and robot.cmd[0] < v0 - 1e-3, 2, feed=False):
                raise SystemExit(f"no slower Twist after the wall scan (v0 {v0})")
            lat.append(robot.cmd[2] - sent)
    finally:
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGTERM)
            try:
                proc.wait(5)
            except subprocess.TimeoutExpired:
                os.kill(proc.pid, signal.SIGKILL)
                proc.wait()
        ex.shutdown()
        ctx.try_shutdown()
    ticks = next((line for line in reversed(log.read_text().splitlines()) if "stopped:" in line),
                 "no statistics line")
    return stats(lat), ticks


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=40)
    args = ap.parse_args()
    for exe in (NODE, FMU):
        if not exe.is_file():
            sys.exit(f"{exe} is missing: run the README's test command first")
    with tempfile.TemporaryDirectory() as d:
        for rate, domain in ((20.0, 73), (200.0, 74)):
            lat, ticks = run(rate, domain, args.trials, d)
            print(f"scan published -> slower Twist received, node at {rate:5} Hz, rclpy robot: {lat}")
            print(f"    node's own figures: {ticks}")
        # The same 20 Hz run with --record: the recording's cost in the node's tick.
        rec = pathlib.Path(d) / "latency.mcap"
        lat, ticks = run(20.0, 75, args.trials, d, ("--record", str(rec)))
        print(f"scan published -> slower Twist received, node at  20.0 Hz, rclpy robot, --record: {lat}")
        print(f"    node's own figures, --record: {ticks}")


if __name__ == "__main__":
    main()
