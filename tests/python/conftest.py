"""Shared fixtures: the packaged FMU a user gets, built by the README's test command."""

import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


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
