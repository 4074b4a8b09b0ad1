"""The tuned FMUs that `tuner tune` writes (FMI 2.0, and FMI 3.0 in fmi3/): fmpy validates
them, their start values equal gains.json, and an instance starts with them."""

import json

import fmpy
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import GAINS


def test_tuned_fmu_validates_and_starts_with_the_tuned_gains(tuned):
    fmu = str(tuned / "KobukiNavigator.fmu")
    gains = json.loads((tuned / "gains.json").read_text())
    assert validate_fmu(fmu) == []
    md = fmpy.read_model_description(fmu)
    starts = {v.name: float(v.start) for v in md.modelVariables if v.name in GAINS}
    assert starts == gains
    defaults = {"k_rho": 0.5, "k_alpha": 1.5, "k_beta": -0.3, "zeta": 0.5, "eta": 0.5, "q_star": 1.0}
    assert starts != defaults, "the search moved at least one gain"

    # The binary starts with the same values the XML declares.
    unzipped = fmpy.extract(fmu)
    refs = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipped,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="tuned",
    )
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    values = slave.getReal([refs[n] for n in GAINS])
    slave.terminate()
    slave.freeInstance()
    assert dict(zip(GAINS, values)) == gains


def test_tune_writes_the_tuned_fmi3_navigator_beside_the_fmi2_one(tuned):
    fmu = str(tuned / "fmi3" / "KobukiNavigator.fmu")
    gains = json.loads((tuned / "gains.json").read_text())
    assert validate_fmu(fmu) == []
    md = fmpy.read_model_description(fmu)
    assert md.fmiVersion == "3.0"
    assert md.instantiationToken == fmpy.read_model_description(str(tuned / "KobukiNavigator.fmu")).guid
    starts = {v.name: float(v.start) for v in md.modelVariables if v.name in GAINS}
    assert starts == gains
    refs = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU3Slave(
        guid=md.instantiationToken,
        unzipDirectory=fmpy.extract(fmu),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="tuned3",
    )
    slave.instantiate()
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()
    values = slave.getFloat64([refs[n] for n in GAINS])
    slave.terminate()
    slave.freeInstance()
    assert dict(zip(GAINS, values)) == gains
