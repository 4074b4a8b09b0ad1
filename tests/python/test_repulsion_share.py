"""scripts/repulsion_share.py, the guide's count of the steps in which the paper's repulsive
field acts: with the default gains (η 0.5, Q* 1.0) the field acts on a BARN world and turns
the middle goal; with η near zero it never turns it."""

import json
import re
import subprocess
import sys

from conftest import ROOT

DEFAULTS = {"k_rho": 0.5, "k_alpha": 1.5, "k_beta": -0.3, "zeta": 0.5, "eta": 0.5, "q_star": 1.0}


def shares(tmp_path, gains):
    g = tmp_path / "gains.json"
    g.write_text(json.dumps(gains))
    world = ROOT / "models" / "worlds" / "barn" / "world_0.world"
    out = subprocess.run([sys.executable, str(ROOT / "scripts" / "repulsion_share.py"), str(g), str(world)],
                         capture_output=True, text=True, timeout=300, check=True).stdout
    m = re.search(r"(\d+)/1 reached.*repulsive force in ([\d.]+)% of (\d+) steps, turning the middle goal "
                  r"by > 5 deg in ([\d.]+)%", out)
    assert m, out
    return int(m.group(1)), float(m.group(2)), int(m.group(3)), float(m.group(4))


def test_the_field_acts_with_the_papers_gains_and_not_with_a_tiny_eta(tmp_path, fmu_path):
    reached, acts, steps, turns = shares(tmp_path, DEFAULTS)
    assert reached == 1 and steps > 100
    assert acts > 20.0 and turns > 5.0, (acts, turns)
    reached, acts, steps, turns = shares(tmp_path, dict(DEFAULTS, eta=1e-6))
    assert acts > 0.0 and turns == 0.0, (acts, turns)
