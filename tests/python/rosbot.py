"""What the rclpy tests of the ROS 2 node share: the node as a child process (stopped by its
pid, always), and a Kobuki robot written with rclpy over Fast DDS.

The robot is the packaged KobukiPlant.fmu (the Kobuki's motor lag, wheel-speed saturation and
acceleration limiter, encoder odometry and a simulated RPLidar A2) stepped through fmpy. It
drives the wheels from the `geometry_msgs/Twist` it receives, as the Kobuki driver does, and
publishes `nav_msgs/Odometry` and a `sensor_msgs/LaserScan` with the sensor-data QoS, as
`rplidar_ros` does. With a clock it also publishes `rosgraph_msgs/Clock` and stamps
everything with simulated time."""

import math
import os
import pathlib
import signal
import subprocess
import time

import rclpy
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from rclpy.time import Time
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Int32, String

import packaged
from conftest import ROOT, slave

NODE_EXE = ROOT / "target" / "release" / "kobuki-navigator-node"
NAV_FMU = packaged.NAVIGATOR
# RViz's "2D Goal Pose" tool: reliable, volatile, the last 10.
GOAL_QOS = QoSProfile(depth=10)


class NodeProcess:
    """`kobuki-navigator-node` as a child process on `domain`, its stderr in a file. `stop`
    sends SIGTERM to its pid, then SIGKILL after `within` seconds."""

    def __init__(self, domain, log_dir, args=(), fmu=NAV_FMU):
        if not NODE_EXE.is_file():
            raise AssertionError(f"{NODE_EXE} is missing: build it with `cargo build --release -p ros2-node`")
        self.log = pathlib.Path(log_dir) / f"node-{domain}.log"
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_DISTRO="jazzy")
        with open(self.log, "wb") as err:
            self.proc = subprocess.Popen([str(NODE_EXE), "--fmu", str(fmu), *args], env=env,
                                         stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err)

    def stderr(self):
        return self.log.read_text(errors="replace")

    def kill(self):
        """SIGKILL to its pid: no chance to close anything."""
        if self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGKILL)
            self.proc.wait()

    def stop(self, within=5.0):
        """The exit code (None if it had to be killed) and the stderr."""
        if self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(within)
            except subprocess.TimeoutExpired:
                os.kill(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
                return None, self.stderr()
        return self.proc.returncode, self.stderr()


class Ros:
    """An rclpy context of its own on `domain`, and one executor for every node in it."""

    def __init__(self, domain):
        self.domain = domain
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.executor = SingleThreadedExecutor(context=self.context)

    def node(self, name):
        n = Node(name, context=self.context)
        self.executor.add_node(n)
        return n

    def spin_for(self, seconds):
        """Handles callbacks for `seconds` of wall time."""
        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return
            self.executor.spin_once(timeout_sec=min(left, 0.005))

    def spin_until(self, done, timeout):
        end = time.monotonic() + timeout
        while not done():
            if time.monotonic() > end:
                return False
            self.executor.spin_once(timeout_sec=0.01)
        return True

    def close(self):
        self.executor.shutdown()
        self.context.try_shutdown()


def quaternion(yaw):
    return 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)


class Robot:
    """A Kobuki in `world` (a file the plant reads) from `start`, whose lidar has the plant
    FMU's beams (`plant`: an FMU packaged with 720 for the RPLidar A2 driver's scan)."""

    def __init__(self, ros, plant, world, start=(0.0, 0.0, 0.0), clock=False, cmd_vel="/cmd_vel",
                 status_ns="/navigator"):
        self.ros = ros
        self.node = ros.node("kobuki")
        self.fmu, self.vr = slave(plant, f"plant-{ros.domain}")
        self.fmu.setString([self.vr["world.file"]], [str(world)])
        self.fmu.setReal([self.vr[k] for k in ("start.x", "start.y", "start.theta")], list(start))
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.beams = sum(1 for k in self.vr if k.startswith("lidar.range["))
        self.scan_refs = [self.vr[f"lidar.range[{i}]"] for i in range(1, self.beams + 1)]
        self.angle_min, self.angle_increment, self.range_min, self.range_max = self.fmu.getReal(
            [self.vr[k] for k in ("lidar.angle_min", "lidar.angle_increment", "lidar.range_min", "lidar.range_max")])
        self.t = 0.0
        self.clock = clock
        self.cmd = (0.0, 0.0)
        self.twists = 0
        self.twist_log = []
        self.scans = 0
        self.status = None
        self.filter_status = None
        self.text = None
        self.mid = None
        self.min_clearance = math.inf
        self.collided = False
        n = self.node
        self.scan_pub = n.create_publisher(LaserScan, "/scan", qos_profile_sensor_data)
        self.odom_pub = n.create_publisher(Odometry, "/odom", qos_profile_sensor_data)
        self.goal_pub = n.create_publisher(PoseStamped, "/goal_pose", GOAL_QOS)
        self.clock_pub = n.create_publisher(Clock, "/clock", 10) if clock else None
        n.create_subscription(Twist, cmd_vel, self._on_twist, 10)
        n.create_subscription(Int32, f"{status_ns}/status", lambda m: setattr(self, "status", m.data), 10)
        n.create_subscription(Int32, f"{status_ns}/filter_status", lambda m: setattr(self, "filter_status", m.data), 10)
        n.create_subscription(String, f"{status_ns}/status_text", lambda m: setattr(self, "text", m.data), 10)
        n.create_subscription(PoseStamped, f"{status_ns}/middle_goal", lambda m: setattr(self, "mid", m), 10)
        self.check()

    def _on_twist(self, m):
        self.cmd = (m.linear.x, m.angular.z)
        self.twists += 1
        self.twist_log.append(self.cmd)

    def stamp(self):
        if self.clock:
            return Time(nanoseconds=round(self.t * 1e9)).to_msg()
        return self.node.get_clock().now().to_msg()

    def pose(self):
        return tuple(self.fmu.getReal([self.vr[k] for k in ("pose.x", "pose.y", "pose.theta")]))

    def check(self):
        clearance = self.fmu.getReal([self.vr["clearance"]])[0]
        self.min_clearance = min(self.min_clearance, clearance)
        self.collided |= bool(self.fmu.getBoolean([self.vr["collision"]])[0])

    def step(self, h):
        """Moves the plant by `h` [s] under the latest command, as the Kobuki driver turns a
        Twist into wheel speeds."""
        v, w = self.cmd
        g = packaged.geometry()
        left = (v - w * g.half_track_m) / g.wheel_radius_m
        right = (v + w * g.half_track_m) / g.wheel_radius_m
        self.fmu.setReal([self.vr["wheel.left"], self.vr["wheel.right"]], [left, right])
        self.fmu.doStep(self.t, h)
        self.t += h
        self.check()

    def publish_clock(self):
        if self.clock_pub is not None:
            self.clock_pub.publish(Clock(clock=self.stamp()))

    def publish_scan(self):
        s = LaserScan()
        s.header.stamp = self.stamp()
        s.header.frame_id = "laser"
        s.angle_min = self.angle_min
        s.angle_increment = self.angle_increment
        s.angle_max = self.angle_min + (self.beams - 1) * self.angle_increment
        s.scan_time = 0.1
        s.range_min, s.range_max = self.range_min, self.range_max
        # The plant writes 0 for no return, as the RPLidar SDK; the driver publishes inf.
        s.ranges = [r if r > 0 else math.inf for r in self.fmu.getReal(self.scan_refs)]
        self.scan_pub.publish(s)
        self.scans += 1

    def publish_odom(self):
        x, y, th = self.fmu.getReal([self.vr[k] for k in ("odom.x", "odom.y", "odom.theta")])
        o = Odometry()
        o.header.stamp = self.stamp()
        o.header.frame_id = "odom"
        o.child_frame_id = "base_footprint"
        o.pose.pose.position.x, o.pose.pose.position.y = x, y
        q = quaternion(th)
        o.pose.pose.orientation.x, o.pose.pose.orientation.y, o.pose.pose.orientation.z, o.pose.pose.orientation.w = q
        o.twist.twist.linear.x, o.twist.twist.angular.z = self.cmd
        self.odom_pub.publish(o)

    def send_goal(self, x, y, yaw, frame="odom"):
        g = PoseStamped()
        g.header.stamp = self.stamp()
        g.header.frame_id = frame
        g.pose.position.x, g.pose.position.y = x, y
        g.pose.orientation.x, g.pose.orientation.y, g.pose.orientation.z, g.pose.orientation.w = quaternion(yaw)
        self.goal_pub.publish(g)

    def drive(self, until, timeout_s, h=0.05, speed=1.0, scans=True, odom=True, every=None):
        """Steps the plant by `h` [s] of simulated time per `h / speed` [s] of wall time,
        publishing the clock, odometry and scan each step, until `until(self)` or
        `timeout_s` of wall time. `every(self)` runs each step. True if `until` held."""
        end = time.monotonic() + timeout_s
        next_wall = time.monotonic()
        while time.monotonic() < end:
            if every is not None:
                every(self)
            if until(self):
                return True
            self.step(h)
            self.publish_clock()
            if odom:
                self.publish_odom()
            if scans:
                self.publish_scan()
            next_wall += h / speed
            self.ros.spin_for(max(0.0, next_wall - time.monotonic()))
        return until(self)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
