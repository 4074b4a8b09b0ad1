"""The ROS 2 node against the ROS 2 stack itself: rclpy 9 over Fast DDS (the default
middleware), from the PyPI wheels, on loopback. rclpy nodes play the Kobuki and its lidar
(rosbot.py); the node is the binary a user runs, with the packaged FMU. Each test has its own
DDS domain, and stops the node by its pid."""

import itertools
import json
import math
import subprocess
import time

import pytest
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from conftest import GAINS, ROOT
from geometry_msgs.msg import PoseStamped
from rosbot import NodeProcess, Robot, Ros

WORLDS = ROOT / "models" / "worlds"
TUNER = ROOT / "target" / "release" / "tuner"
# The node's status codes while it brakes (ros2/node/src/control.rs).
NO_GOAL, SCAN_STALE, ODOM_STALE = 10, 12, 14
_domains = itertools.count(140)


@pytest.fixture(scope="module")
def plant720(tmp_path_factory):
    """KobukiPlant.fmu packaged with 720 beams from -pi: the RPLidar A2 driver's scan."""
    out = tmp_path_factory.mktemp("fmu720")
    subprocess.run([str(ROOT / "target" / "release" / "package"), "--beams", "720", "--out", str(out)],
                   check=True, capture_output=True)
    return out / "KobukiPlant.fmu"


@pytest.fixture
def ros():
    r = Ros(next(_domains))
    yield r
    r.close()


@pytest.fixture
def start_node(ros, tmp_path):
    """Starts the node on the test's domain; every node started is stopped after the test."""
    started = []

    def start(*args):
        n = NodeProcess(ros.domain, tmp_path, args)
        started.append(n)
        return n

    yield start
    for n in started:
        n.stop()


def goal_until_taken(goal, resend_s=0.3):
    """An `every` for Robot.drive: resends the goal until the node has it (discovery takes a
    moment)."""
    last = [-math.inf]

    def every(robot):
        if robot.status in (None, NO_GOAL) and time.monotonic() - last[0] > resend_s:
            robot.send_goal(*goal)
            last[0] = time.monotonic()

    return every


def call(ros, future, timeout=5.0):
    assert ros.spin_until(future.done, timeout), "no answer from the node's parameter service"
    return future.result()


def replay(rec, *args):
    """`tuner replay` of `rec`: its exit status and its report."""
    out = subprocess.run([str(TUNER), "replay", str(rec), *args], capture_output=True, text=True, timeout=120)
    return out.returncode, out.stdout + out.stderr


def test_fig4_closed_loop_arrives_with_rplidar_scans_on_the_system_clock(ros, start_node, plant720):
    node = start_node()
    robot = Robot(ros, plant720, WORLDS / "paper-fig4.toml")
    goal = (4.0, 0.0, 0.0)
    # The status and its text are two topics: wait for both of the tick that arrives.
    arrived = robot.drive(lambda r: r.status == 1 and r.text == "arrived", timeout_s=90,
                          every=goal_until_taken(goal))
    code, log = node.stop()
    x, y, _ = robot.pose()
    assert arrived, f"not arrived: pose {robot.pose()}, status {robot.status} ({robot.text})\n{log}"
    assert math.hypot(x - goal[0], y - goal[1]) <= 0.1, robot.pose()
    assert not robot.collided and robot.min_clearance > 0.0, robot.min_clearance
    assert code == 0, log
    # The status topics decode in rclpy with their types and values.
    assert robot.filter_status in range(0, 5)
    assert robot.mid.header.frame_id == "odom"
    print(f"\nfig4 with rclpy: {robot.t:.1f} s simulated, least clearance {robot.min_clearance:.3f} m\n"
          f"{log.splitlines()[-1]}")
    robot.close()


def test_a_barn_world_is_driven_through_on_sim_time_faster_than_real_time(ros, start_node, plant720, tmp_path):
    """use_sim_time: the node ticks on /clock, which the robot runs at four times real time;
    its stamps are simulated time. Its recording replays bit for bit, and becomes a world that
    the tuner's simulation drives through."""
    rec = tmp_path / "barn0.mcap"
    node = start_node("--record", str(rec), "--ros-args", "-p", "use_sim_time:=true")
    robot = Robot(ros, plant720, WORLDS / "barn" / "world_0.world", start=(-2.25, 3.0, math.pi / 2), clock=True)
    goal = (-2.25, 13.0, math.pi / 2)
    t0 = time.monotonic()
    arrived = robot.drive(lambda r: r.status == 1, timeout_s=100, speed=4.0, every=goal_until_taken(goal))
    wall = time.monotonic() - t0
    code, log = node.stop()
    assert arrived, f"not arrived: pose {robot.pose()}, status {robot.status} ({robot.text})\n{log}"
    x, y, _ = robot.pose()
    assert math.hypot(x - goal[0], y - goal[1]) <= 1.0, robot.pose()  # the BARN protocol
    assert not robot.collided and robot.min_clearance > 0.0, robot.min_clearance
    assert robot.t > 1.5 * wall, f"{robot.t:.1f} s simulated in {wall:.1f} s"
    stamp = robot.mid.header.stamp.sec + robot.mid.header.stamp.nanosec * 1e-9
    assert 0.0 < stamp <= robot.t + 1e-9, f"the middle goal is stamped {stamp} s, on the clock"
    assert "on /clock" in log and code == 0, log
    robot.close()
    code, report = replay(rec, "--check")
    assert code == 0 and "bit for bit" in report, report
    made = tmp_path / "made" / "barn0.toml"
    subprocess.run([str(TUNER), "world-from", str(rec), "--out", str(made)], check=True, capture_output=True)
    run = subprocess.run([str(TUNER), "simulate", "--out", str(tmp_path / "sim"), str(made)], check=True,
                         capture_output=True, text=True).stdout
    assert " reached " in run, run


def test_stale_scans_and_odometry_brake_and_driving_resumes(ros, start_node, plant720):
    node = start_node()
    robot = Robot(ros, plant720, WORLDS / "paper-fig4.toml")
    goal = (4.0, 0.0, 0.0)
    assert robot.drive(lambda r: r.status in (0, 4) and r.cmd[0] > 0.05, timeout_s=20,
                       every=goal_until_taken(goal)), f"not driving: {robot.status} {robot.text}"
    # No scan: brake after the scan timeout (0.5 s).
    assert robot.drive(lambda r: r.status == SCAN_STALE, timeout_s=3, scans=False), robot.status
    robot.ros.spin_for(0.2)
    assert robot.cmd == (0.0, 0.0) and robot.text.startswith("braking: no scan"), robot.text
    assert robot.drive(lambda r: r.status in (0, 4), timeout_s=3), robot.status
    # No odometry: brake after the odometry timeout (0.2 s).
    assert robot.drive(lambda r: r.status == ODOM_STALE, timeout_s=3, odom=False), robot.status
    robot.ros.spin_for(0.2)
    assert robot.cmd == (0.0, 0.0) and robot.text.startswith("braking: no odometry"), robot.text
    assert robot.drive(lambda r: r.status in (0, 4), timeout_s=3), robot.status
    _, log = node.stop()
    assert log.count("braking: no scan for") == 1 and log.count("braking: no odometry for") == 1, log
    robot.close()


def test_a_goal_from_rclpy_takes_over_mid_run(ros, start_node, plant720):
    node = start_node()
    robot = Robot(ros, plant720, WORLDS / "paper-fig4.toml")
    first, second = (4.0, 0.0, 0.0), (0.5, -1.5, -math.pi / 2)
    assert robot.drive(lambda r: r.pose()[0] > 0.6, timeout_s=20, every=goal_until_taken(first))
    robot.send_goal(*second)
    assert robot.drive(lambda r: r.mid is not None and r.mid.pose.position.y < -0.1, timeout_s=5)
    arrived = robot.drive(lambda r: r.status == 1, timeout_s=60)
    _, log = node.stop()
    x, y, _ = robot.pose()
    assert arrived and math.hypot(x - second[0], y - second[1]) <= 0.1, (robot.pose(), robot.text, log)
    assert not robot.collided
    robot.close()


def wait_for_node(ros, probe, name, ns, timeout=10.0):
    assert ros.spin_until(lambda: (name, ns) in probe.get_node_names_and_namespaces(), timeout), \
        probe.get_node_names_and_namespaces()


def test_rclpys_graph_lists_the_node_with_every_topic_and_its_type(ros, start_node):
    start_node()
    probe = ros.node("probe")
    wait_for_node(ros, probe, "kobuki_navigator", "/")
    expected_pubs = {
        "/cmd_vel": ["geometry_msgs/msg/Twist"],
        "/navigator/status": ["std_msgs/msg/Int32"],
        "/navigator/filter_status": ["std_msgs/msg/Int32"],
        "/navigator/status_text": ["std_msgs/msg/String"],
        "/navigator/middle_goal": ["geometry_msgs/msg/PoseStamped"],
        "/parameter_events": ["rcl_interfaces/msg/ParameterEvent"],
    }
    expected_subs = {
        "/scan": ["sensor_msgs/msg/LaserScan"],
        "/odom": ["nav_msgs/msg/Odometry"],
        "/goal_pose": ["geometry_msgs/msg/PoseStamped"],
    }

    def listed():
        pubs = dict(probe.get_publisher_names_and_types_by_node("kobuki_navigator", "/"))
        subs = dict(probe.get_subscriber_names_and_types_by_node("kobuki_navigator", "/"))
        return all(pubs.get(k) == v for k, v in expected_pubs.items()) and \
            all(subs.get(k) == v for k, v in expected_subs.items())

    assert ros.spin_until(listed, 10.0), (
        probe.get_publisher_names_and_types_by_node("kobuki_navigator", "/"),
        probe.get_subscriber_names_and_types_by_node("kobuki_navigator", "/"))
    expected_services = {f"/kobuki_navigator/{s}": [f"rcl_interfaces/srv/{t}"] for s, t in [
        ("get_parameters", "GetParameters"), ("get_parameter_types", "GetParameterTypes"),
        ("set_parameters", "SetParameters"), ("set_parameters_atomically", "SetParametersAtomically"),
        ("describe_parameters", "DescribeParameters"), ("list_parameters", "ListParameters")]}

    def services():
        return dict(probe.get_service_names_and_types_by_node("kobuki_navigator", "/"))

    assert ros.spin_until(lambda: services() == expected_services, 10.0), services()
    # The lidar's sensor-data QoS (best effort) matches the node's subscription.
    scan_subs = probe.get_subscriptions_info_by_topic("/scan")
    assert [i.node_name for i in scan_subs] == ["kobuki_navigator"], scan_subs


def test_remapping_renaming_and_namespacing_work_as_in_rclcpp(ros, start_node, plant720):
    start_node("--ros-args", "-r", "__node:=nav1", "-r", "__ns:=/robot1", "-r", "cmd_vel:=/commands/velocity")
    probe = ros.node("probe")
    wait_for_node(ros, probe, "nav1", "/robot1")

    def topics():
        pubs = dict(probe.get_publisher_names_and_types_by_node("nav1", "/robot1"))
        subs = dict(probe.get_subscriber_names_and_types_by_node("nav1", "/robot1"))
        return pubs, subs

    # Discovery reports a node's endpoints one by one: wait for every one of them.
    want_pubs = {"/commands/velocity", "/robot1/navigator/status", "/robot1/navigator/middle_goal"}
    want_subs = {"/robot1/scan", "/robot1/odom", "/robot1/goal_pose"}
    assert ros.spin_until(lambda: want_pubs <= set(topics()[0]) and want_subs <= set(topics()[1]), 10.0), \
        topics()
    pubs, subs = topics()
    assert "/robot1/cmd_vel" not in pubs
    # The remapped command topic carries the node's Twist, and its parameters live under
    # its new name.
    robot = Robot(ros, plant720, WORLDS / "paper-fig4.toml", cmd_vel="/commands/velocity",
                  status_ns="/robot1/navigator")
    assert robot.drive(lambda r: r.twists > 0, timeout_s=10)
    client = AsyncParameterClient(probe, "/robot1/nav1")
    assert client.wait_for_services(timeout_sec=10.0)
    assert call(ros, client.get_parameters(["cmd_vel_topic"])).values[0].string_value == "/commands/velocity"
    robot.close()


def test_ros2_param_set_changes_k_rho_in_the_running_node_and_refuses_a_bad_value(ros, start_node):
    node = start_node("--ros-args", "-p", "k_rho:=0.7", "-p", "robot.latency:=0.02")
    probe = ros.node("probe")
    client = AsyncParameterClient(probe, "/kobuki_navigator")
    assert client.wait_for_services(timeout_sec=10.0)

    def get(*names):
        vals = call(ros, client.get_parameters(list(names))).values
        return [v.double_value for v in vals]

    assert get("k_rho", "robot.latency") == [0.7, 0.02]
    r = call(ros, client.set_parameters([Parameter("k_rho", value=-1.0)])).results[0]
    assert not r.successful and r.reason == "variable `k_rho` = -1 is invalid: valid range is > 0", r.reason
    assert get("k_rho") == [0.7], "the running FMU keeps its value"
    r = call(ros, client.set_parameters([Parameter("k_rho", value=1.2)])).results[0]
    assert r.successful, r.reason
    assert get("k_rho") == [1.2]
    r = call(ros, client.set_parameters([Parameter("lidar.mount.yaw", value=1.0)])).results[0]
    assert not r.successful and "read-only" in r.reason, r.reason
    r = call(ros, client.set_parameters([Parameter("rate", value=5000.0)])).results[0]
    assert not r.successful and "[0.5, 1000]" in r.reason, r.reason
    d = call(ros, client.describe_parameters(["k_rho", "lidar.mount.yaw", "apf.repulsion"])).descriptors
    assert d[0].floating_point_range[0].from_value == 0.0 and "k_rho" in d[0].description
    assert d[1].read_only
    assert (d[2].integer_range[0].from_value, d[2].integer_range[0].to_value) == (0, 1)
    # An Integer parameter of the FMU is set as one (fmi2SetInteger).
    r = call(ros, client.set_parameters([Parameter("apf.repulsion", value=1)])).results[0]
    assert r.successful, r.reason
    assert call(ros, client.get_parameters(["apf.repulsion"])).values[0].integer_value == 1
    listed = call(ros, client.list_parameters(["lidar"], 0)).result
    assert {"lidar.mount.yaw", "lidar.range_max"} <= set(listed.names) and "lidar.mount" in listed.prefixes
    _, log = node.stop()
    assert "variable `k_rho` = -1 is invalid" in log


@pytest.mark.xfail(strict=True, reason="a service reply that ros2-client (RustDDS) fragments, above "
                   "about 1.2 kB, does not reach a Fast DDS client; topics of any size do")
def test_a_service_reply_larger_than_one_datagram_reaches_rclpy(ros, start_node):
    """`ros2 param list` without a prefix, and a get of every parameter (`ros2 param dump`):
    replies of over 1.2 kB."""
    start_node()
    probe = ros.node("probe")
    client = AsyncParameterClient(probe, "/kobuki_navigator")
    assert client.wait_for_services(timeout_sec=10.0)
    names = call(ros, client.list_parameters([], 0)).result.names
    assert set(GAINS) | {"rate", "use_sim_time", "lidar.mount.yaw", "robot.latency"} <= set(names)


def test_the_tuners_ros2_params_file_starts_the_node_with_the_tuned_gains(ros, start_node, tuned):
    gains = json.loads((tuned / "gains.json").read_text())
    start_node("--ros-args", "--params-file", str(tuned / "ros2_params.yaml"))
    probe = ros.node("probe")
    client = AsyncParameterClient(probe, "/kobuki_navigator")
    assert client.wait_for_services(timeout_sec=10.0)
    values = call(ros, client.get_parameters(GAINS)).values
    assert dict(zip(GAINS, (v.double_value for v in values))) == gains


def segment_distance(p, a, b):
    (px, py), (ax, ay), (bx, by) = p, a, b
    dx, dy = bx - ax, by - ay
    t = max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy)))
    return math.hypot(px - ax - t * dx, py - ay - t * dy)


# The walls of models/worlds/u-trap.toml.
U_TRAP = [((2.5, -1.2), (2.5, 1.2)), ((1.2, 1.2), (2.5, 1.2)), ((1.2, -1.2), (2.5, -1.2))]


def test_rviz_markers_and_the_escape_path_decode_and_match_the_fmus_outputs(ros, start_node, plant720):
    """In the U-trap, on sim time: the markers come at their rate, the middle goal marker is
    the middle goal the node published at that tick, the total force is the sum of the two
    others, every obstacle point lies on a wall the lidar saw, and while escaping the plan
    leaves from the robot along free space. `markers:=false` switches them off."""
    from nav_msgs.msg import Path
    from visualization_msgs.msg import Marker, MarkerArray

    start_node("--ros-args", "-p", "use_sim_time:=true", "-p", "markers_rate:=4.0")
    robot = Robot(ros, plant720, WORLDS / "u-trap.toml", clock=True)
    arrays, paths, mids = [], [], {}
    key = lambda h: (h.stamp.sec, h.stamp.nanosec)  # noqa: E731
    robot.node.create_subscription(MarkerArray, "/kobuki_navigator/markers", arrays.append, 50)
    robot.node.create_subscription(Path, "/kobuki_navigator/plan", paths.append, 50)
    robot.node.create_subscription(PoseStamped, "/navigator/middle_goal", lambda m: mids.__setitem__(key(m.header), m), 200)
    goal = (4.5, 0.0, 0.0)
    arrived = robot.drive(lambda r: r.status == 1, timeout_s=100, speed=4.0, every=goal_until_taken(goal))
    assert arrived, f"not arrived: {robot.pose()} {robot.text}"
    assert not robot.collided
    assert arrays, "no MarkerArray"
    secs = lambda h: h.stamp.sec + h.stamp.nanosec * 1e-9  # noqa: E731
    span = secs(arrays[-1].markers[0].header) - secs(arrays[0].markers[0].header)
    rate = (len(arrays) - 1) / span
    assert 3.5 <= rate <= 4.0 + 1e-9, f"{len(arrays)} arrays in {span:.2f} s simulated"
    matched = 0
    for a in arrays:
        by_ns = {}
        for m in a.markers:
            by_ns.setdefault(m.ns, []).append(m)
            assert m.header.frame_id == "odom"
        assert set(by_ns) == {"obstacles", "forces", "middle_goal", "plan"}, set(by_ns)
        mid = by_ns["middle_goal"][0]
        published = mids.get(key(mid.header))
        if published is not None:
            matched += 1
            assert mid.pose == published.pose, "the middle goal of the same tick"
        att, rep, tot = sorted(by_ns["forces"], key=lambda m: m.id)
        assert att.type == rep.type == tot.type == Marker.ARROW
        assert att.points[0] == rep.points[0] == tot.points[0], "every arrow starts at the robot"
        o = att.points[0]
        for axis in ("x", "y"):
            f = lambda m: getattr(m.points[1], axis) - getattr(o, axis)  # noqa: E731
            assert math.isclose(f(tot), f(att) + f(rep), abs_tol=1e-9), "total = attractive + repulsive"
        # On a wall, within what the robot moves while the lidar's scan is held (its scan
        # period, 0.1 s, at up to 0.7 m/s).
        for p in by_ns["obstacles"][0].points:
            assert min(segment_distance((p.x, p.y), *w) for w in U_TRAP) < 0.08, (p.x, p.y)
    assert matched >= len(arrays) // 2, f"{matched} of {len(arrays)} arrays matched a middle goal by stamp"
    escaping = [p for p in paths if len(p.poses) >= 2]
    assert escaping, "no plan published while escaping (the U-trap needs the escape)"
    for p in escaping:
        pts = [(q.pose.position.x, q.pose.position.y) for q in p.poses]
        assert all(min(segment_distance(q, *w) for w in U_TRAP) > 0.1 for q in pts[1:]), pts
    assert any(len(m.points) >= 2 for a in arrays for m in a.markers if m.ns == "plan" and m.action == Marker.ADD)
    assert len(paths[-1].poses) == 0, "the path is cleared when the escape ends"
    # Switched off at run time: no more arrays.
    client = AsyncParameterClient(robot.node, "/kobuki_navigator")
    assert client.wait_for_services(timeout_sec=10.0)
    assert call(ros, client.set_parameters([Parameter("markers", value=False)])).results[0].successful
    ros.spin_for(0.3)
    n = len(arrays)
    robot.drive(lambda r: False, timeout_s=1.0, speed=4.0)
    assert len(arrays) == n, "markers:=false stops them"
    robot.close()


def read_recording(path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        topics = {}
        for schema, channel, message, msg in reader.iter_decoded_messages():
            topics.setdefault(channel.topic, []).append((message.log_time, message.publish_time, schema.name, msg))
    return summary, metadata, topics


def test_record_writes_what_the_node_received_and_sent_and_sigterm_closes_it(ros, start_node, plant720, fmu_path,
                                                                            tmp_path):
    rec = tmp_path / "node.mcap"
    node = start_node("--record", str(rec), "--ros-args", "-p", "k_rho:=0.7")
    robot = Robot(ros, plant720, WORLDS / "paper-fig4.toml")
    goal = (4.0, 0.0, 0.0)
    assert robot.drive(lambda r: r.pose()[0] > 0.5, timeout_s=30, every=goal_until_taken(goal))
    # A parameter set while the node drives is recorded on /parameter_events.
    client = AsyncParameterClient(robot.node, "/kobuki_navigator")
    assert client.wait_for_services(timeout_sec=10.0)
    assert call(ros, client.set_parameters([Parameter("k_rho", value=0.9)])).results[0].successful
    assert robot.drive(lambda r: r.pose()[0] > 1.0, timeout_s=30)
    code, log = node.stop()
    assert code == 0, log
    ros.spin_for(0.3)
    summary, metadata, topics = read_recording(rec)
    types = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert types == {
        "/scan": "sensor_msgs/msg/LaserScan", "/odom": "nav_msgs/msg/Odometry",
        "/goal_pose": "geometry_msgs/msg/PoseStamped", "/cmd_vel": "geometry_msgs/msg/Twist",
        "/navigator/status": "std_msgs/msg/Int32", "/navigator/filter_status": "std_msgs/msg/Int32",
        "/navigator/status_text": "std_msgs/msg/String", "/navigator/middle_goal": "geometry_msgs/msg/PoseStamped",
        "/kobuki_navigator/markers": "visualization_msgs/msg/MarkerArray",
        "/kobuki_navigator/tick": "std_msgs/msg/Float64",
        "/parameter_events": "rcl_interfaces/msg/ParameterEvent"}, types
    ticks = int(log.split("stopped: ")[1].split(" ticks")[0])
    assert len(topics["/cmd_vel"]) == ticks + 1, "every tick's Twist and the last zero one"
    assert len(topics["/kobuki_navigator/tick"]) == ticks
    assert topics["/cmd_vel"][-1][3].linear.x == 0.0
    # The Twists the robot received are the recorded ones, in order.
    got = robot.twist_log[-50:]
    recorded = [(m.linear.x, m.angular.z) for _, _, _, m in topics["/cmd_vel"]]
    assert got == recorded[len(recorded) - len(got):], "the last 50 Twists"
    # Every scan as it arrived: its header stamp is the publish time.
    scans = topics["/scan"]
    assert 0.9 * robot.scans <= len(scans) <= robot.scans
    for log_time, publish_time, _, m in scans:
        assert publish_time == m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
        assert log_time >= publish_time and len(m.ranges) == 720
    assert topics["/goal_pose"][-1][3].pose.position.x == 4.0
    assert metadata["kobuki_navigator.parameters"]["k_rho"] == "0.7"
    assert metadata["kobuki_navigator.parameters"]["use_sim_time"] == "false"
    [(_, _, _, event)] = topics["/parameter_events"]
    assert [(p.name, p.value.double_value) for p in event.changed_parameters] == [("k_rho", 0.9)]
    robot.close()

    # Replayed through the FMU it was made with, and in-process: the same bits.
    for backend in (["--backend", "fmu", "--fmu", fmu_path], ["--backend", "in-process"]):
        code, report = replay(rec, *backend, "--check", "--out", str(tmp_path / "replay.mcap"))
        assert code == 0, report
        assert f"commands identical to the recording: {ticks} of {ticks} ticks, bit for bit" in report, report
        assert "1 parameter sets from /parameter_events" in report, report
    _, _, replayed = read_recording(tmp_path / "replay.mcap")
    assert [(m.linear.x, m.angular.z) for _, _, _, m in replayed["/cmd_vel"]] == recorded[:-1]
    # A what-if: other gains on the same inputs command otherwise, and --check says so.
    code, report = replay(rec, "--set", "k_rho=0.3", "--check")
    assert code == 1 and "commands differ in" in report and "overridden by --gains/--set" in report, report
    assert (tmp_path / "node.replay.mcap").is_file(), "the default output is beside the recording"


def test_a_recording_of_a_killed_node_reads_up_to_its_last_complete_chunk(ros, start_node, plant720, tmp_path):
    from mcap.stream_reader import StreamReader
    from mcap.records import Message

    rec = tmp_path / "killed.mcap"
    node = start_node("--record", str(rec))
    robot = Robot(ros, plant720, WORLDS / "paper-fig4.toml")
    goal = (4.0, 0.0, 0.0)
    assert robot.drive(lambda r: r.pose()[0] > 0.5, timeout_s=30, every=goal_until_taken(goal))
    node.kill()
    messages = 0
    with open(rec, "rb") as f:
        try:
            for record in StreamReader(f).records:
                messages += isinstance(record, Message)
        except Exception:  # the torn end: the last, incomplete chunk
            pass
    assert messages > 100, f"{messages} messages before the tear"
    robot.close()
    code, report = replay(rec, "--backend", "in-process")
    assert code == 0, report
    assert report.startswith("truncated recording: "), report
    assert "commands identical to the recording" in report, report
