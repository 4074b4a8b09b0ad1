"""Shared fixtures: the packaged FMU a user gets, built by the README's test command."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]

# The six gains by their FMU names.
GAINS = ["k_rho", "k_alpha", "k_beta", "zeta", "eta", "q_star"]


@pytest.fixture(scope="session")
def fmu_path() -> str:
    path = pathlib.Path(os.environ.get("KOBUKI_NAVIGATOR_FMU", ROOT / "target" / "fmu" / "KobukiNavigator.fmu"))
    if not path.is_file():
        pytest.fail(f"{path} is missing: build it with `cargo run --release -p fmu --bin package`")
    return str(path)


@pytest.fixture(scope="session")
def packager() -> pathlib.Path:
    exe = ROOT / "target" / "release" / "package"
    if not exe.is_file():
        pytest.fail(f"{exe} is missing: build it with `cargo build --release -p fmu`")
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
