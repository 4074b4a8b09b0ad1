"""target/fmu/KobukiNavigation.ssp, the two-FMU system as an SSP 1.0 archive: fmpy reads it
with schema validation, every navigator input is fed once or bound, and fmpy's SSP
simulation drives the robot to the paper's Fig. 4 goal (4, 0) without collision. The tuned
archive that `tuner tune` writes carries the tuned gains."""

import json
import math
import pathlib
import zipfile

import numpy as np
from fmpy import read_model_description
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd
from fmpy.validation import validate_fmu

from conftest import GAINS


def _ssp(fmu_path):
    return str(pathlib.Path(fmu_path).with_name("KobukiNavigation.ssp"))


def _bound(ssd):
    """The parameter set bound at the system level: {name: (type, value)}."""
    (binding,) = ssd.system.parameterBindings
    (pset,) = binding.parameterValues
    return pset, {p.name: (p.type, p.value) for p in pset.parameters}


def test_the_archive_validates_and_holds_both_fmus(fmu_path):
    path = _ssp(fmu_path)
    ssd = read_ssd(path, validate=True)
    assert [e.name for e in ssd.system.elements] == ["navigator", "plant"]
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        assert {"SystemStructure.ssd", "resources/KobukiNavigator.fmu", "resources/KobukiPlant.fmu",
                "resources/KobukiNavigation.ssv"} <= names
        out = pathlib.Path(fmu_path).parent / "ssp-unpacked"
        z.extractall(out)
    for fmu in ("KobukiNavigator.fmu", "KobukiPlant.fmu"):
        assert validate_fmu(str(out / "resources" / fmu)) == []
    _, bound = _bound(ssd)
    # Real bindings only: OMSimulator's Python API fails on String ones, and fmpy reads a
    # Boolean binding's text as true.
    assert {t for t, _ in bound.values()} == {"Real"}
    assert {"navigator.goal.x", "navigator.goal.y", "navigator.goal.theta", "plant.start.x"} <= bound.keys()
    assert {f"navigator.{g}" for g in GAINS} <= bound.keys()


def test_every_navigator_input_has_exactly_one_incoming_connection_or_a_binding(fmu_path):
    path = _ssp(fmu_path)
    ssd = read_ssd(path, validate=True)
    _, bound = _bound(ssd)
    md = read_model_description(str(pathlib.Path(fmu_path)))
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    incoming = {}
    for c in ssd.system.connections:
        assert c.startConnector == c.endConnector, "name to name"
        if c.endElement == "navigator":
            assert c.startElement == "plant"
            incoming[c.endConnector] = incoming.get(c.endConnector, 0) + 1
    for name in inputs:
        if name.startswith("goal."):
            assert name not in incoming and f"navigator.{name}" in bound, name
        else:
            assert incoming.get(name) == 1, name
    assert set(incoming) <= set(inputs)
    nav = next(e for e in ssd.system.elements if e.name == "navigator")
    assert {c.name for c in nav.connectors if c.kind == "input"} == set(incoming)
    plant = next(e for e in ssd.system.elements if e.name == "plant")
    wheels = [c for c in ssd.system.connections if c.endElement == "plant"]
    assert sorted(c.endConnector for c in wheels) == ["wheel.left", "wheel.right"]
    assert {c.name for c in plant.connectors if c.kind == "input"} == {"wheel.left", "wheel.right"}


def test_fmpy_simulates_the_ssp_to_the_fig4_goal_without_collision(fmu_path):
    path = _ssp(fmu_path)
    pset, _ = _bound(read_ssd(path, validate=True))
    result = simulate_ssp(path, stop_time=30.0, step_size=0.05, parameter_set=pset)
    x, y = result["plant.pose.x"], result["plant.pose.y"]
    assert not result["plant.collision"].any()
    assert result["plant.clearance"].min() > 0.1
    reached = np.hypot(x - 4.0, y) < 0.1
    assert reached.any(), (x[-1], y[-1])
    assert math.hypot(x[-1] - 4.0, y[-1]) < 0.05


def test_the_tuned_ssp_carries_the_tuned_gains(tuned):
    path = str(tuned / "KobukiNavigation.ssp")
    gains = json.loads((tuned / "gains.json").read_text())
    ssd = read_ssd(path, validate=True)
    _, bound = _bound(ssd)
    assert {g: float(bound[f"navigator.{g}"][1]) for g in GAINS} == gains
    # The archive's navigator is the tuned FMU, whose start values are the same gains.
    with zipfile.ZipFile(path) as z:
        z.extract("resources/KobukiNavigator.fmu", tuned / "ssp")
    md = read_model_description(str(tuned / "ssp" / "resources" / "KobukiNavigator.fmu"))
    assert {v.name: float(v.start) for v in md.modelVariables if v.name in GAINS} == gains
