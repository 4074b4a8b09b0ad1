"""The Python examples of the README and the guide (docs/src/) run as a new user pastes
them, from the repository root, and print no flood: no fmpy "missing input" warning, no
libcosim debug log."""

import re
import subprocess
import sys

import pytest

from conftest import ROOT


def _example(name):
    pages = [ROOT / "README.md", *sorted((ROOT / "docs" / "src").glob("*.md"))]
    found = [m.group(1) for page in pages
             for m in re.finditer(rf"<!-- example:{name} -->\n```python\n(.*?)```",
                                  page.read_text(), re.S)]
    assert len(found) == 1, f"example `{name}` stands {len(found)} times in the README and guide"
    return found[0]


def _run(code):
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         timeout=300, check=False)
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout + out.stderr


def test_the_fmpy_example_sets_every_input_and_prints_no_warning(fmu_path):
    log = _run(_example("fmpy"))
    assert "missing input" not in log and "Warning" not in log, log[:2000]
    (line,) = [l for l in log.splitlines() if l.startswith("middle goal at 3 s:")]
    x, y = map(float, line.split(":")[1].split())
    # One bounded step (apf.step_max = 0.6 m) toward the goal on the left.
    assert x == pytest.approx(0.0, abs=1e-9) and y == pytest.approx(0.6), line


def test_the_libcosim_example_is_quiet(fmu_path):
    log = _run(_example("libcosim"))
    assert len(log.splitlines()) <= 5, log[:2000]
    assert "debug" not in log.lower() and "info" not in log.lower(), log[:2000]


def test_the_ssp_example_reaches_the_fig4_goal(fmu_path):
    log = _run(_example("ssp"))
    (line,) = [l for l in log.splitlines() if l.startswith("final pose:")]
    x, y = map(float, line.split(":")[1].split())
    assert abs(x - 4.0) < 0.05 and abs(y) < 0.05, line
    assert len(log.splitlines()) <= 3, log[:2000]


def test_the_fmi3_example_sets_the_scan_as_one_array_and_veers_away():
    log = _run(_example("fmpy3"))
    (wheels,) = [l for l in log.splitlines() if l.startswith("wheels at 1 s:")]
    left, right = map(float, wheels.split(":")[1].split("#")[0].split())
    assert left > right > 0, wheels
    (mid,) = [l for l in log.splitlines() if l.startswith("middle goal:")]
    x, y = map(float, mid.split(":")[1].split())
    assert x > 0 and y < 0, mid
    assert len(log.splitlines()) == 2, log[:2000]


def test_the_mcap_example_prints_the_final_true_pose():
    tuner = ROOT / "target" / "release" / "tuner"
    subprocess.run([str(tuner), "simulate", "--out", "target/simulate/u-trap", "--mcap", "target/u-trap.mcap",
                    "models/scenarios/hard/u-trap.toml"], cwd=ROOT, check=True, capture_output=True)
    log = _run(_example("mcap"))
    (line,) = [l for l in log.splitlines() if l.startswith("final true pose at")]
    t, rest = line.removeprefix("final true pose at ").split(" s:")
    x, y = map(float, rest.split())
    assert float(t) > 10.0 and abs(x - 4.5) < 0.15 and abs(y) < 0.15, line
