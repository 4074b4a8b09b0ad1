"""The realistic robot profile is the same in the plant FMU as in-process: the packaged
KobukiPlant.fmu with `profile` = 1 and a seed, driven by the packaged navigator told the
profile's latency, moves along the very trajectory that `tuner simulate --profile realistic`
computes for that seed, bit for bit."""

import csv
import subprocess

import pytest

from conftest import ROOT, slave
from packaged import NAVIGATOR as NAV, PLANT

POSE = ["pose.x", "pose.y", "pose.theta"]
ODOM = ["odom.x", "odom.y", "odom.theta"]


@pytest.mark.parametrize("seed", [3, 8])
def test_the_realistic_plant_fmu_follows_the_in_process_trajectory(tmp_path, seed):
    tuner = ROOT / "target" / "release" / "tuner"
    if not tuner.is_file():
        pytest.fail(f"{tuner} is missing: build it with `cargo build --release -p tuner`")
    subprocess.run([str(tuner), "simulate", "--profile", "realistic", "--seed", str(seed),
                    "--out", str(tmp_path), str(ROOT / "models" / "scenarios" / "paper-fig4.toml")],
                   check=True, capture_output=True)
    with open(tmp_path / "trajectory.csv") as f:
        reference = [(float(r["x_m"]), float(r["y_m"]), float(r["theta_rad"])) for r in csv.DictReader(f)]

    nav, nv = slave(NAV, "nav")
    plant, pv = slave(PLANT, "plant")
    plant.setInteger([pv["profile"], pv["seed"]], [1, seed])
    nav.setReal([nv["robot.latency"]], [0.05])
    for f in (nav, plant):
        f.enterInitializationMode()
    nav.setReal([nv["goal.x"], nv["goal.y"], nv["goal.theta"]], [4.0, 0.0, 0.0])
    for f in (nav, plant):
        f.exitInitializationMode()
    scan_out = [pv[f"lidar.range[{i}]"] for i in range(1, 361)]
    scan_in = [nv[f"lidar.range[{i}]"] for i in range(1, 361)]
    h = 0.05
    steps = min(len(reference), 300)
    trace = []
    for n in range(steps):
        trace.append(tuple(plant.getReal([pv[p] for p in POSE])))
        nav.setReal([nv[p] for p in ODOM], plant.getReal([pv[p] for p in ODOM]))
        nav.setReal(scan_in, plant.getReal(scan_out))
        nav.doStep(n * h, h)
        plant.setReal([pv["wheel.left"], pv["wheel.right"]],
                      nav.getReal([nv["wheel.left"], nv["wheel.right"]]))
        plant.doStep(n * h, h)
    for f in (nav, plant):
        f.terminate()
        f.freeInstance()
    assert trace == reference[:steps]  # every bit
    assert trace[-1][0] > 1.0, "the robot drove toward the goal"
    # Not the ideal robot's run: the profile is on in both.
    ideal = tmp_path / "ideal"
    subprocess.run([str(tuner), "simulate", "--out", str(ideal),
                    str(ROOT / "models" / "scenarios" / "paper-fig4.toml")], check=True, capture_output=True)
    with open(ideal / "trajectory.csv") as f:
        plain = [(float(r["x_m"]), float(r["y_m"]), float(r["theta_rad"])) for r in csv.DictReader(f)]
    assert plain[:steps] != trace
