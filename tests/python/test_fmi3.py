"""The packaged FMI 3.0 FMUs (target/fmu/fmi3/) in fmpy: validation, the interface against
the FMI 2.0 one, a closed loop to the paper's Fig. 2 pose through FMU3Slave, the FMI 3.0
navigator and plant together bit for bit as their FMI 2.0 twins, FMU states, and bad
input."""

import math
import pathlib
import subprocess
import sys
import zipfile
from xml.etree import ElementTree

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import slave, unicycle
from packaged import FMI3_DIR as FMI3, NAVIGATOR as NAV2, NAVIGATOR3 as NAV3, PLANT as PLANT2
from packaged import PLANT3, ROOT


@pytest.fixture(scope="module", autouse=True)
def packaged():
    for p in (NAV3, PLANT3, NAV2, PLANT2):
        if not p.is_file():
            pytest.fail(f"{p} is missing: build it with `cargo run --release -p fmu-packager --bin package`")


@pytest.mark.parametrize("path", [NAV3, PLANT3], ids=["navigator", "plant"])
def test_validate_reports_no_problems(path):
    assert validate_fmu(str(path)) == []
    fmpy_cli = pathlib.Path(sys.executable).parent / "fmpy"
    out = subprocess.run([str(fmpy_cli), "validate", str(path)], capture_output=True, text=True, check=False)
    assert "No problems found" in out.stdout, out.stdout + out.stderr


@pytest.mark.parametrize("fmi3, fmi2", [(NAV3, NAV2), (PLANT3, PLANT2)], ids=["navigator", "plant"])
def test_the_interface_is_the_fmi2_one_with_the_scan_as_one_array(fmi3, fmi2):
    md3, md2 = read_model_description(str(fmi3)), read_model_description(str(fmi2))
    assert md3.fmiVersion == "3.0" and md3.instantiationToken == md2.guid
    with zipfile.ZipFile(fmi3) as z:
        cs = ElementTree.fromstring(z.read("modelDescription.xml")).find("CoSimulation").attrib
    for flag in ("canGetAndSetFMUState", "canSerializeFMUState", "canHandleVariableCommunicationStepSize"):
        assert cs[flag] == "true", flag
    assert cs["providesIntermediateUpdate"] == "false"
    with zipfile.ZipFile(fmi3) as z:
        assert f"binaries/x86_64-linux/{cs['modelIdentifier']}.so" in z.namelist()
    v3 = {v.name: v for v in md3.modelVariables}
    v2 = {v.name: v for v in md2.modelVariables}
    scan = v3["lidar.range"]
    assert scan.type == "Float64" and [d.start for d in scan.dimensions] == [360]
    assert scan.valueReference == v2["lidar.range[1]"].valueReference
    assert v3["time"].causality == "independent"
    # Each FMI 2.0 array `name[1]` … `name[n]` is one FMI 3.0 variable `name` of n elements.
    scalars = {n for n in v2 if "[" not in n}
    arrays = {}
    for n in v2:
        if "[" in n:
            arrays.setdefault(n.split("[")[0], []).append(n)
    assert set(v3) == scalars | set(arrays) | {"time"}
    for name, elements in arrays.items():
        assert [d.start for d in v3[name].dimensions] == [len(elements)], name
        assert v3[name].valueReference == v2[f"{name}[1]"].valueReference, name
    for n in scalars:
        a, b = v3[n], v2[n]
        unit3 = a.unit or (a.declaredType.unit if a.declaredType else None)
        assert (a.valueReference, a.causality, a.variability, unit3) == (b.valueReference, b.causality, b.variability, b.unit), n
        assert {"Real": "Float64", "Integer": "Int32"}.get(b.type, b.type) == a.type, n
        assert a.start == b.start, n
    units = {u.name for u in md3.unitDefinitions}
    assert {"m", "rad", "rad/s", "s"} <= units


def test_fmu3slave_drives_the_navigator_to_the_paper_fig2_pose():
    fmu, vr = slave(NAV3, "fig2")
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    goal = (3.0, 3.0, math.pi / 2)
    fmu.setFloat64([vr["goal.x"], vr["goal.y"], vr["goal.theta"]], list(goal))
    fmu.setFloat64([vr["lidar.range"]], [math.inf] * 360)  # the whole scan in one call
    x = y = th = 0.0
    h = 0.05
    arrived = None
    for n in range(600):
        fmu.setFloat64([vr["odom.x"], vr["odom.y"], vr["odom.theta"]], [x, y, th])
        _, terminate, early, last = fmu.doStep(currentCommunicationPoint=n * h, communicationStepSize=h)
        assert not terminate and not early and last == pytest.approx((n + 1) * h)
        left, right = fmu.getFloat64([vr["wheel.left"], vr["wheel.right"]])
        assert abs(left) <= 20 + 1e-9 and abs(right) <= 20 + 1e-9
        if fmu.getInt32([vr["status.code"]])[0] == 1:
            arrived = n * h
            break
        x, y, th = unicycle(x, y, th, left, right, h)
    assert fmu.getFloat64([vr["time"]]) == [pytest.approx((n + 1) * h)]
    fmu.terminate()
    fmu.freeInstance()
    assert arrived is not None and arrived < 30.0
    assert math.hypot(x - goal[0], y - goal[1]) < 0.05
    assert abs(math.atan2(math.sin(th - goal[2]), math.cos(th - goal[2]))) < 0.1


POSE = ["odom.x", "odom.y", "odom.theta"]
WHEELS = ["wheel.left", "wheel.right"]


def _fig4(version, steps=200):
    """Navigator and plant of one FMI version in closed loop through Fig. 4: the plant's
    pose and scan, step by step."""
    h = 0.05
    if version == 3:
        nav, nv = slave(NAV3, "nav")
        plant, pv = slave(PLANT3, "plant")
        for f in (nav, plant):
            f.enterInitializationMode(startTime=0.0)
        get, set_ = (lambda f, vrs, n=None: f.getFloat64(vrs, n)), (lambda f, vrs, v: f.setFloat64(vrs, v))
        scan_out, scan_in = [pv["lidar.range"]], [nv["lidar.range"]]
    else:
        nav, nv = slave(NAV2, "nav")
        plant, pv = slave(PLANT2, "plant")
        for f in (nav, plant):
            f.enterInitializationMode()
        get, set_ = (lambda f, vrs, n=None: f.getReal(vrs)), (lambda f, vrs, v: f.setReal(vrs, v))
        scan_out = [pv[f"lidar.range[{i}]"] for i in range(1, 361)]
        scan_in = [nv[f"lidar.range[{i}]"] for i in range(1, 361)]
    set_(nav, [nv["goal.x"], nv["goal.y"], nv["goal.theta"]], [4.0, 0.0, 0.0])
    for f in (nav, plant):
        f.exitInitializationMode()
    trace = []
    for n in range(steps):
        pose = get(plant, [pv[p] for p in POSE])
        scan = get(plant, scan_out, 360)
        set_(nav, [nv[p] for p in POSE], pose)
        set_(nav, scan_in, scan)
        nav.doStep(n * h, h)
        wheels = get(nav, [nv[w] for w in WHEELS])
        set_(plant, [pv[w] for w in WHEELS], wheels)
        plant.doStep(n * h, h)
        trace.append((*pose, *wheels))
    for f in (nav, plant):
        f.terminate()
        f.freeInstance()
    return trace


def test_fmi3_navigator_and_plant_give_the_fmi2_trajectory_bit_for_bit():
    fmi3, fmi2 = _fig4(3), _fig4(2)
    assert len(fmi3) == len(fmi2) == 200
    assert fmi3 == fmi2  # float equality: every bit
    x, y = fmi3[-1][:2]
    assert x > 2.0, "the robot drove toward the goal"


def test_fmu_states_continue_bit_for_bit():
    fmu, vr = slave(NAV3, "state")
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    fmu.setFloat64([vr["goal.x"], vr["goal.y"]], [3.0, 1.0])
    scan = [math.inf] * 360
    scan[170:190] = [0.9] * 20
    fmu.setFloat64([vr["lidar.range"]], scan)
    h = 0.05
    outputs = [vr["wheel.left"], vr["wheel.right"], vr["mid.x"], vr["mid.y"]]

    def run(t0, n):
        out = []
        for k in range(n):
            fmu.setFloat64([vr["odom.x"]], [0.01 * (t0 + k)])
            fmu.doStep((t0 + k) * h, h)
            out.append(fmu.getFloat64(outputs))
        return out

    run(0, 10)
    state = fmu.getFMUState()
    first = run(10, 20)
    fmu.setFMUState(state)
    assert run(10, 20) == first
    blob = fmu.serializeFMUState(state)
    fmu.freeFMUState(state)
    fmu.terminate()
    fmu.freeInstance()

    other, _ = slave(NAV3, "restored")
    restored = other.deserializeFMUState(blob)
    other.setFMUState(restored)
    fmu = other
    assert run(10, 20) == first
    other.freeFMUState(restored)
    other.terminate()
    other.freeInstance()


def test_bad_input_gets_the_fmi2_answers(capfd):
    fmu, vr = slave(NAV3, "bad")
    with pytest.raises(FMICallException):
        fmu.setFloat64([vr["k_rho"]], [-1.0])
    with pytest.raises(FMICallException):
        fmu.setFloat64([vr["lidar.range"]], [1.0] * 359)  # one value short
    with pytest.raises(FMICallException):
        fmu.setFloat64([vr["lidar.range"] + 1], [1.0])  # an element has no reference of its own
    with pytest.raises(FMICallException):
        fmu.setFloat64([vr["time"]], [1.0])
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, 0.05)  # before initialisation
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        fmu.getInt32([vr["k_rho"]])
    fmu.setFloat64([vr["goal.x"], vr["odom.x"]], [3.0, float("nan")])
    fmu.doStep(0.0, 0.05)  # fmi3Warning: not raised
    assert fmu.getFloat64([vr["wheel.left"], vr["wheel.right"]]) == [0.0, 0.0]
    assert fmu.getInt32([vr["status.code"]]) == [3]
    with pytest.raises(FMICallException):
        fmu.doStep(0.05, -1.0)
    with pytest.raises(FMICallException):
        fmu.doStep(7.0, 0.05)
    with pytest.raises(FMICallException):
        fmu.enterEventMode()
    fmu.setFloat64([vr["odom.x"]], [0.0])
    fmu.doStep(0.05, 0.05)
    assert fmu.getInt32([vr["status.code"]]) == [0]
    fmu.terminate()
    fmu.freeInstance()
    log = capfd.readouterr().out
    assert "[ERROR] variable `k_rho` = -1 is invalid: valid range is > 0" in log
    assert "nValues = 359 is invalid: the 1 value references hold 360 values" in log
    assert "is element 2 of the array `lidar.range`" in log
    assert "`time`, the independent variable: it cannot be set" in log
    assert "variable `k_rho` (vr" in log and "is Float64, not Int32" in log
    assert "Illegal call sequence: fmi3DoStep is not allowed in state Instantiated" in log
    assert "[WARNING] input `odom.x` = NaN is invalid" in log and "safe stop" in log
    assert "communicationStepSize = -1 is invalid" in log
    assert "currentCommunicationPoint = 7 does not match" in log
    assert "fmi3EnterEventMode (the FMU has no event mode: hasEventMode = false) is not supported" in log


def test_event_mode_and_model_exchange_are_refused_with_a_reason(capfd):
    md = read_model_description(str(NAV3))
    fmu = FMU3Slave(
        guid=md.instantiationToken,
        unzipDirectory=extract(str(NAV3)),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="events",
    )
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.instantiate(eventModeUsed=True)
    wrong = FMU3Slave(
        guid="{not-this-token}",
        unzipDirectory=extract(str(NAV3)),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="token",
    )
    with pytest.raises(Exception, match="Failed to instantiate"):
        wrong.instantiate()
    log = capfd.readouterr().out
    assert "eventModeUsed = true is not supported: KobukiNavigator has no event mode" in log
    assert "instantiationToken {not-this-token} does not match this binary's instantiation token" in log


# FMI 2.0's names of what FMI 3.0 renames; messages are otherwise the same text.
RENAMED = [
    ("fmi2SetReal", "fmi3SetFloat64"),
    ("fmi2GetReal", "fmi3GetFloat64"),
    ("fmi2DoStep", "fmi3DoStep"),
    ("fmi2ExitInitializationMode", "fmi3ExitInitializationMode"),
    ("StepComplete", "StepMode"),
    ("is Real", "is Float64"),
]


def _bad_calls(version, capfd):
    """The same bad calls through FMI 2.0 or FMI 3.0: what each returned, and every logged
    line, in FMI 3.0's names."""
    if version == 3:
        fmu, vr = slave(NAV3, "same")
        set_, get = fmu.setFloat64, fmu.getFloat64
        init = lambda: fmu.enterInitializationMode(startTime=0.0)  # noqa: E731
    else:
        fmu, vr = slave(NAV2, "same")
        set_, get = fmu.setReal, fmu.getReal
        init = fmu.enterInitializationMode
    answers = []

    def call(f, *args):
        """Whether the call failed, and what a get returned."""
        try:
            r = f(*args)
            answers.append(("ok", r if f is get else None))
        except FMICallException:
            answers.append(("error", None))

    capfd.readouterr()
    call(set_, [vr["k_rho"]], [-1.0])
    call(set_, [vr["q_star"]], [0.0])
    call(set_, [vr["filter.weight_v"]], [-1.0])
    call(set_, [vr["wheel.left"]], [1.0])
    call(fmu.doStep, 0.0, 0.05)
    call(set_, [vr["k_alpha"], vr["k_rho"]], [0.4, 0.5])  # each in range, together not
    init()
    call(fmu.exitInitializationMode)
    call(set_, [vr["k_alpha"]], [1.5])
    call(fmu.exitInitializationMode)
    call(set_, [vr["goal.x"], vr["odom.x"]], [3.0, float("nan")])
    call(fmu.doStep, 0.0, 0.05)
    call(get, [vr["wheel.left"], vr["wheel.right"], vr["cmd.v"]])
    call(fmu.doStep, 0.05, -1.0)
    call(fmu.doStep, 7.0, 0.05)
    call(set_, [vr["odom.x"], vr["lidar.range" if version == 3 else "lidar.range[1]"]], [1e308, -1.0] if version == 2 else [1e308] + [-1.0] * 360)
    call(fmu.doStep, 0.05, 0.05)
    fmu.terminate()
    fmu.freeInstance()
    log = capfd.readouterr().out
    for a, b in RENAMED:
        log = log.replace(a, b)
    return answers, [l for l in log.splitlines() if l.startswith("[")]


def test_the_same_bad_input_gets_the_same_answers_as_in_fmi2(capfd):
    answers3, log3 = _bad_calls(3, capfd)
    answers2, log2 = _bad_calls(2, capfd)
    assert answers3 == answers2
    assert log3 == log2
    assert len(log3) >= 8 and any("safe stop" in l for l in log3), log3
