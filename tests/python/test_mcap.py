"""`tuner simulate --mcap`: the run as an MCAP recording with ROS 2 channels, read by two
independent readers, Foxglove's `mcap` with `mcap-ros2-support` and `rosbags` (as a rosbag2
MCAP), and checked against the trajectory.csv of the same run."""

import csv
import json
import math
import subprocess

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from conftest import ROOT

TUNER = ROOT / "target" / "release" / "tuner"
TYPES = {
    "/scan": "sensor_msgs/msg/LaserScan",
    "/odom": "nav_msgs/msg/Odometry",
    "/ground_truth": "nav_msgs/msg/Odometry",
    "/goal_pose": "geometry_msgs/msg/PoseStamped",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/navigator/status": "std_msgs/msg/Int32",
    "/navigator/markers": "visualization_msgs/msg/MarkerArray",
}


def yaw(q):
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


@pytest.fixture(scope="module")
def u_trap(tmp_path_factory):
    """The U-trap (the escape plans a path) simulated with --mcap: the recording and the
    trajectory rows."""
    if not TUNER.is_file():
        pytest.fail(f"{TUNER} is missing: build it with `cargo build --release -p tuner`")
    out = tmp_path_factory.mktemp("mcap")
    rec = out / "run.mcap"
    subprocess.run([str(TUNER), "simulate", "--out", str(out), "--mcap", str(rec),
                    str(ROOT / "models" / "scenarios" / "hard" / "u-trap.toml")], check=True, capture_output=True)
    with open(out / "trajectory.csv") as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    return rec, rows


def decoded(path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        summary.profile = reader.get_header().profile
        by_topic = {}
        for schema, channel, message, msg in reader.iter_decoded_messages():
            by_topic.setdefault(channel.topic, []).append((message.log_time, schema.name, msg))
    return summary, by_topic


def test_every_channel_decodes_as_its_ros_type_with_the_runs_values(u_trap):
    rec, rows = u_trap
    summary, topics = decoded(rec)
    assert summary.profile == "ros2"
    assert {c.topic: (summary.schemas[c.schema_id].name, summary.schemas[c.schema_id].encoding, c.message_encoding)
            for c in summary.channels.values()} == {t: (ty, "ros2msg", "cdr") for t, ty in TYPES.items()}
    n = len(rows)
    for t in ("/odom", "/ground_truth", "/cmd_vel", "/navigator/status"):
        assert len(topics[t]) == n, t
    # Each scan once, when the 10 Hz lidar took it, stamped with that time.
    scans = topics["/scan"]
    assert len(scans) == math.ceil(n / 2)
    for k, (log_time, _, m) in enumerate(scans):
        assert log_time == round(k * 0.1 * 1e9) == m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
    # Simulated time, in nanoseconds, equal to the header stamps.
    for (log_time, _, m), r in zip(topics["/ground_truth"], rows):
        assert log_time == round(r["t_s"] * 1e9)
        assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == log_time
    last, gt, odom = rows[-1], topics["/ground_truth"][-1][2], topics["/odom"][-1][2]
    assert (gt.pose.pose.position.x, gt.pose.pose.position.y) == (last["x_m"], last["y_m"])
    assert yaw(gt.pose.pose.orientation) == pytest.approx(last["theta_rad"], abs=1e-12)
    assert (odom.pose.pose.position.x, odom.pose.pose.position.y) == (last["odom_x_m"], last["odom_y_m"])
    assert gt.header.frame_id == "odom" and gt.child_frame_id == "base_footprint"
    for (_, _, cmd), (_, _, st), r in zip(topics["/cmd_vel"], topics["/navigator/status"], rows):
        assert (cmd.linear.x, cmd.angular.z, st.data) == (r["v_m_s"], r["omega_rad_s"], int(r["status"]))
    (_, _, goal), = topics["/goal_pose"]
    assert (goal.pose.position.x, goal.pose.position.y) == (4.5, 0.0)
    scan = topics["/scan"][0][2]
    assert len(scan.ranges) == 360 and scan.angle_min == pytest.approx(-math.pi)
    assert scan.header.frame_id == "laser"
    assert all(scan.range_min <= r <= scan.range_max or r == math.inf for r in scan.ranges)


def test_the_markers_show_the_world_the_navigator_and_its_escape_path(u_trap):
    rec, rows = u_trap
    _, topics = decoded(rec)
    arrays = topics["/navigator/markers"]
    span = (arrays[-1][0] - arrays[0][0]) * 1e-9
    assert (len(arrays) - 1) / span == pytest.approx(5.0, rel=0.02), "5 Hz"
    world = arrays[0][2].markers[0]
    assert world.ns == "world" and len(world.points) == 2 * 3, "the U-trap's three walls"
    assert all(m.ns != "world" for _, _, a in arrays[1:] for m in a.markers), "the world once"
    by_time = {round(r["t_s"] * 1e9): r for r in rows}
    escaped = 0
    for t, _, a in arrays:
        ns = {m.ns: m for m in a.markers}
        r = by_time[t]
        mid = ns["middle_goal"].pose.position
        assert (mid.x, mid.y) == (r["mid_x_m"], r["mid_y_m"]), "the middle goal of that step"
        forces = sorted((m for m in a.markers if m.ns == "forces"), key=lambda m: m.id)
        total = forces[2].points[1]
        assert (total.x - r["odom_x_m"], total.y - r["odom_y_m"]) == pytest.approx((r["force_x"], r["force_y"]), abs=1e-12)
        if int(r["status"]) == 4:
            assert ns["plan"].action == 0 and len(ns["plan"].points) >= 2, "escaping: a plan"
            escaped += 1
        else:
            assert ns["plan"].action == 2, "not escaping: the plan deleted"
    assert escaped > 0, "the U-trap needs the escape"


def test_rosbags_reads_it_as_a_rosbag2_mcap(u_trap):
    rec, rows = u_trap
    with AnyReader([rec], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == TYPES
        gt = [c for c in reader.connections if c.topic == "/ground_truth"]
        last = None
        count = 0
        for conn, t, raw in reader.messages(connections=gt):
            last = (t, reader.deserialize(raw, conn.msgtype))
            count += 1
    assert count == len(rows)
    t, m = last
    assert t == round(rows[-1]["t_s"] * 1e9)
    assert (m.pose.pose.position.x, m.pose.pose.position.y) == (rows[-1]["x_m"], rows[-1]["y_m"])


def test_mcap_takes_one_scenario(tmp_path):
    scenarios = ROOT / "models" / "scenarios"
    out = subprocess.run([str(TUNER), "simulate", "--out", str(tmp_path), "--mcap", str(tmp_path / "x.mcap"),
                          str(scenarios / "paper-fig2.toml"), str(scenarios / "paper-fig4.toml")],
                         capture_output=True, text=True)
    assert out.returncode != 0 and "--mcap FILE records one scenario; 2 were given" in out.stderr, out.stderr


def test_a_world_from_a_recorded_barn_world_is_driven_through_by_tuned_gains(tuned, tmp_path):
    """Record BARN world 10 on the realistic robot, make a scenario of it with `world-from`,
    and score the tuned gains on it: the place the robot drove, as the tuner sees it."""
    world = ROOT / "models" / "worlds" / "barn" / "world_10.world"
    rec = tmp_path / "barn10.mcap"
    subprocess.run([str(TUNER), "simulate", "--profile", "realistic", "--out", str(tmp_path), "--mcap", str(rec),
                    str(world)], check=True, capture_output=True)
    made = tmp_path / "made" / "barn10.toml"
    out = subprocess.run([str(TUNER), "world-from", str(rec), "--out", str(made)], check=True, capture_output=True,
                         text=True).stdout
    assert "obstacle circles of radius 0.025 m" in out, out
    text = (tmp_path / "made" / "barn10-world.toml").read_text()
    assert text.count("[[circle]]") > 500
    assert "start = [-2.25, 3.0," in made.read_text() and "goal = [-2.25, 13.0," in made.read_text()
    scores = tmp_path / "eval.json"
    subprocess.run([str(TUNER), "eval", "--gains", str(tuned / "gains.json"), "--profile", "realistic",
                    "--seeds", "3", "--json", str(scores), str(made)], check=True, capture_output=True)
    summary = json.loads(scores.read_text())["summary"]
    assert summary["success_rate"] == 1.0 and summary["near_collisions"] == 0, summary
