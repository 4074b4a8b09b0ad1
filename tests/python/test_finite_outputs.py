"""Every output of both packaged FMUs is finite by default, at every step: OMSimulator stops a
simulation on any non-finite Real it reads. Navigator and plant run in closed loop in fmpy
through the Fig. 4 world, where many beams see nothing; the plant writes 0 for them (the
RPLidar SDK's invalid measurement) unless `lidar.no_return` asks for inf."""

import math
import pathlib

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


class Slave:
    def __init__(self, path, name, start=None):
        self.md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=extract(path),
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        for k, v in (start or {}).items():
            self.fmu.setReal([self.vr[k]], [v])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.real_outputs = [v.valueReference for v in self.md.modelVariables
                             if v.causality == "output" and v.type == "Real"]
        self.names = {v.valueReference: v.name for v in self.md.modelVariables}

    def outputs(self):
        return np.array(self.fmu.getReal(self.real_outputs))

    def set(self, names, values):
        self.fmu.setReal([self.vr[n] for n in names], list(values))

    def get(self, names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def _nonfinite(slave, values):
    return [slave.names[r] for r, v in zip(slave.real_outputs, values) if not math.isfinite(v)]


def test_both_fmus_write_only_finite_outputs_in_closed_loop(fmu_path):
    plant_path = str(pathlib.Path(fmu_path).with_name("KobukiPlant.fmu"))
    plant = Slave(plant_path, "plant")
    nav = Slave(fmu_path, "navigator", {"goal.x": 4.0})
    beams = [f"lidar.range[{i}]" for i in range(1, 361)]
    fed = ["odom.x", "odom.y", "odom.theta"] + beams
    h = 0.05
    no_return_seen = 0
    for n in range(int(25 / h)):
        p = plant.outputs()
        assert not _nonfinite(plant, p), (n, _nonfinite(plant, p))
        values = plant.get(fed)
        no_return_seen = max(no_return_seen, sum(1 for r in values[3:] if r == 0.0))
        nav.set(fed, values)
        nav.fmu.doStep(currentCommunicationPoint=n * h, communicationStepSize=h)
        o = nav.outputs()
        assert not _nonfinite(nav, o), (n, _nonfinite(nav, o))
        plant.set(["wheel.left", "wheel.right"], nav.get(["wheel.left", "wheel.right"]))
        plant.fmu.doStep(currentCommunicationPoint=n * h, communicationStepSize=h)
    x, y = plant.get(["pose.x", "pose.y"])
    plant.close()
    nav.close()
    assert no_return_seen > 100, "the run has beams that see nothing"
    assert math.hypot(x - 4.0, y) < 0.1, (x, y)


@pytest.mark.parametrize("value", [math.inf, 13.0])
def test_lidar_no_return_asks_for_another_value(fmu_path, value):
    plant = Slave(str(pathlib.Path(fmu_path).with_name("KobukiPlant.fmu")), "plant-inf",
                  {"lidar.no_return": value})
    # Straight ahead of the start of Fig. 4 nothing is within range.
    assert plant.get(["lidar.range[181]"]) == [value]
    plant.close()
