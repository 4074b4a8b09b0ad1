"""The packaged KobukiNavigator.fmu in fmpy: validation, simulate_fmu with an input signal,
a closed loop to the paper's Fig. 2 pose, bad input, and another beam count."""

import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from conftest import slave, unicycle


def test_validate_reports_no_problems(fmu_path):
    assert validate_fmu(fmu_path) == []
    fmpy_cli = pathlib.Path(sys.executable).parent / "fmpy"
    out = subprocess.run([str(fmpy_cli), "validate", fmu_path], capture_output=True, text=True, check=False)
    assert "No problems found" in out.stdout, out.stdout + out.stderr


def test_simulate_fmu_follows_an_input_signal(fmu_path):
    # The goal jumps from straight ahead to the left at t = 1 s.
    signal = np.array(
        [(0.0, 5.0, 0.0), (0.999, 5.0, 0.0), (1.0, 0.0, 5.0), (3.0, 0.0, 5.0)],
        dtype=[("time", np.float64), ("goal.x", np.float64), ("goal.y", np.float64)],
    )
    result = simulate_fmu(
        fmu_path,
        stop_time=3.0,
        output_interval=0.05,
        input=signal,
        output=["wheel.left", "wheel.right", "mid.x", "mid.y", "polar.rho", "status.code", "cmd.omega"],
    )
    t = result["time"]
    before = result[(t > 0.5) & (t < 0.95)]
    after = result[t > 1.5]
    # Middle goal: a bounded step (apf.step_max = 0.6 m) along the force toward the goal.
    assert np.allclose(before["mid.x"], 0.6) and np.allclose(before["mid.y"], 0.0)
    assert np.allclose(after["mid.x"], 0.0) and np.allclose(after["mid.y"], 0.6)
    assert np.allclose(result["polar.rho"][t > 0.1], 0.6)
    # Odometry stays at the origin, so the robot turns left in place toward the new goal.
    assert np.all(after["cmd.omega"] > 0)
    assert np.all(np.abs(result["wheel.left"]) <= 20 + 1e-9) and np.all(np.abs(result["wheel.right"]) <= 20 + 1e-9)
    assert set(result["status.code"]) == {0}


def test_closed_loop_reaches_the_paper_fig2_pose(fmu_path):
    fmu, vr = slave(fmu_path, "fig2")
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    goal = (3.0, 3.0, math.pi / 2)
    fmu.setReal([vr["goal.x"], vr["goal.y"], vr["goal.theta"]], list(goal))
    x = y = th = 0.0
    h = 0.05
    arrived = None
    for n in range(600):
        fmu.setReal([vr["odom.x"], vr["odom.y"], vr["odom.theta"]], [x, y, th])
        fmu.doStep(currentCommunicationPoint=n * h, communicationStepSize=h)
        left, right = fmu.getReal([vr["wheel.left"], vr["wheel.right"]])
        assert abs(left) <= 20 + 1e-9 and abs(right) <= 20 + 1e-9
        if fmu.getInteger([vr["status.code"]])[0] == 1:
            arrived = n * h
            break
        x, y, th = unicycle(x, y, th, left, right, h)
    fmu.terminate()
    fmu.freeInstance()
    assert arrived is not None and arrived < 30.0
    assert math.hypot(x - goal[0], y - goal[1]) < 0.05
    assert abs(math.atan2(math.sin(th - goal[2]), math.cos(th - goal[2]))) < 0.1


def test_bad_input_gets_its_answer(fmu_path, capfd):
    fmu, vr = slave(fmu_path, "bad")
    with pytest.raises(FMICallException):
        fmu.setReal([vr["k_rho"]], [-1.0])
    with pytest.raises(FMICallException):
        fmu.setReal([vr["q_star"]], [0.0])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.setReal([vr["goal.x"], vr["odom.x"]], [3.0, float("nan")])
    fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.05)  # fmi2Warning: not raised
    assert fmu.getReal([vr["wheel.left"], vr["wheel.right"]]) == [0.0, 0.0]
    assert fmu.getInteger([vr["status.code"]]) == [3]
    with pytest.raises(FMICallException):
        fmu.doStep(currentCommunicationPoint=0.05, communicationStepSize=-1.0)
    with pytest.raises(FMICallException):
        fmu.doStep(currentCommunicationPoint=7.0, communicationStepSize=0.05)
    fmu.setReal([vr["odom.x"]], [0.0])
    fmu.doStep(currentCommunicationPoint=0.05, communicationStepSize=0.05)
    assert fmu.getInteger([vr["status.code"]]) == [0]
    fmu.terminate()
    fmu.freeInstance()
    log = capfd.readouterr().out
    assert "variable `k_rho` = -1 is invalid: valid range is > 0" in log
    assert "[WARNING] input `odom.x` = NaN is invalid" in log and "safe stop" in log
    assert "communicationStepSize = -1 is invalid" in log
    assert "currentCommunicationPoint = 7 does not match" in log


@pytest.mark.parametrize("beams", [720, 1080])
def test_packager_builds_other_beam_counts(packager, tmp_path, beams):
    subprocess.run([str(packager), "--beams", str(beams), "--out", str(tmp_path)], check=True)
    path = str(tmp_path / "KobukiNavigator.fmu")
    assert validate_fmu(path) == []
    md = read_model_description(path)
    names = {v.name: v for v in md.modelVariables}
    assert f"lidar.range[{beams}]" in names and f"lidar.range[{beams + 1}]" not in names
    assert math.isclose(float(names["lidar.angle_increment"].start), 2 * math.pi / beams)
    # And it runs: one return 1 m behind the robot pushes it forward.
    result = simulate_fmu(
        path,
        stop_time=0.1,
        output_interval=0.05,
        start_values={f"lidar.range[{1}]": 0.6, "goal.x": 5.0},
        output=["apf.repulsive.x", "obstacle.distance"],
    )
    assert result["apf.repulsive.x"][-1] > 0
    assert math.isclose(result["obstacle.distance"][-1], 0.6)
