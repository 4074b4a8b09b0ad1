"""Shared fixtures: the packaged FMU a user gets, built by the README's test command."""

import math
import pathlib
import subprocess

import pytest

import packaged
from packaged import ROOT

# The six gains by their FMU names.
GAINS = ["k_rho", "k_alpha", "k_beta", "zeta", "eta", "q_star"]


def unicycle(x, y, th, left, right, h):
    """A plain Kobuki unicycle moved by wheel speeds `left`, `right` [rad/s] for `h` [s],
    integrated exactly, on the navigator FMU's wheel radius and separation."""
    g = packaged.geometry()
    r, half_l = g.wheel_radius_m, g.half_track_m
    v, w = r * (left + right) / 2, r * (right - left) / (2 * half_l)
    if abs(w) < 1e-12:
        x, y = x + v * h * math.cos(th), y + v * h * math.sin(th)
    else:
        x += v / w * (math.sin(th + w * h) - math.sin(th))
        y += v / w * (math.cos(th) - math.cos(th + w * h))
    return x, y, math.atan2(math.sin(th + w * h), math.cos(th + w * h))


def slave(path, name):
    """An instantiated FMU2Slave or FMU3Slave (after the FMU's `fmiVersion`) of the FMU at
    `path`, FMI 2.0's experiment set up at t = 0, and its value references by name."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(path))
    fmi3 = md.fmiVersion.startswith("3")
    fmu = (FMU3Slave if fmi3 else FMU2Slave)(
        guid=md.instantiationToken if fmi3 else md.guid,
        unzipDirectory=extract(str(path)),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    fmu.instantiate()
    if not fmi3:
        fmu.setupExperiment(startTime=0.0)
    return fmu, {v.name: v.valueReference for v in md.modelVariables}


@pytest.fixture(scope="session")
def fmu_path() -> str:
    path = packaged.NAVIGATOR
    if not path.is_file():
        pytest.fail(f"{path} is missing: build it with `cargo run --release -p fmu-packager --bin package`")
    return str(path)


@pytest.fixture(scope="session")
def packager() -> pathlib.Path:
    exe = ROOT / "target" / "release" / "package"
    if not exe.is_file():
        pytest.fail(f"{exe} is missing: build it with `cargo build --release -p fmu-packager`")
    return exe


@pytest.fixture(scope="session")
def tuned(tmp_path_factory, fmu_path):
    """A short `tuner tune` run's output folder (gains, tuned FMU, tuned SSP)."""
    exe = ROOT / "target" / "release" / "tuner"
    if not exe.is_file():
        pytest.fail(f"{exe} is missing: build it with `cargo build --release -p tuner`")
    out = tmp_path_factory.mktemp("tuned")
    scenarios = [ROOT / "models" / "scenarios" / s for s in ("paper-fig2.toml", "paper-fig4.toml")]
    subprocess.run(
        [str(exe), "tune", "--evals", "8", "--out", str(out), *map(str, scenarios)],
        check=True,
        capture_output=True,
    )
    return out
