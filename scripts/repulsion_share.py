"""How much of the paper's repulsive field a navigator uses: the packaged navigator FMU
(with the gains of a gains.json) against the packaged plant FMU on BARN worlds, through
fmpy, counting the steps in which the repulsive force is non-zero and large enough to turn
the middle goal.

    target/venv/bin/python scripts/repulsion_share.py GAINS.json [--set NAME=VALUE] [WORLD...]

Without worlds: the BARN worlds of tuner/sets/eval.list. For each world it prints whether
the robot arrived, the time, the least clearance, the share of steps with a repulsive force,
and the share in which it turns the middle goal by more than 5 degrees; then the totals.
"""

import argparse
import json
import math
import pathlib
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))
from packaged import NAVIGATOR as NAV, PLANT  # noqa: E402 (the FMUs' paths, once)
# The BARN protocol (models/src/scenario.rs): start, goal, success radius [m], time limit [s].
START, GOAL, REACH_M, LIMIT_S = (-2.25, 3.0, math.pi / 2), (-2.25, 13.0, math.pi / 2), 1.0, 100.0
H_S = 0.05
TURN_RAD = math.radians(5.0)


def slave(path, name):
    md = read_model_description(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    return fmu, {v.name: v.valueReference for v in md.modelVariables}


def run(world, params):
    nav, nv = slave(NAV, "nav")
    plant, pv = slave(PLANT, "plant")
    plant.setString([pv["world.file"]], [str(world)])
    plant.setReal([pv[k] for k in ("start.x", "start.y", "start.theta")], list(START))
    for name, value in params.items():
        nav.setReal([nv[name]], [value])
    for f in (nav, plant):
        f.enterInitializationMode()
    nav.setReal([nv[k] for k in ("goal.x", "goal.y", "goal.theta")], list(GOAL))
    for f in (nav, plant):
        f.exitInitializationMode()
    beams = sum(1 for k in nv if k.startswith("lidar.range["))
    scan_out = [pv[f"lidar.range[{i}]"] for i in range(1, beams + 1)]
    scan_in = [nv[f"lidar.range[{i}]"] for i in range(1, beams + 1)]
    odom_out = [pv[k] for k in ("odom.x", "odom.y", "odom.theta")]
    odom_in = [nv[k] for k in ("odom.x", "odom.y", "odom.theta")]
    reads = [nv[k] for k in ("apf.attractive.x", "apf.attractive.y", "apf.repulsive.x", "apf.repulsive.y")]
    steps = with_rep = turned = 0
    least = math.inf
    arrived = collided = False
    t = 0.0
    while t < LIMIT_S:
        nav.setReal(odom_in, plant.getReal(odom_out))
        nav.setReal(scan_in, plant.getReal(scan_out))
        nav.doStep(t, H_S)
        ax, ay, rx, ry = nav.getReal(reads)
        steps += 1
        if rx != 0.0 or ry != 0.0:
            with_rep += 1
            a = math.atan2(ay, ax)
            b = math.atan2(ay + ry, ax + rx)
            if abs(math.atan2(math.sin(b - a), math.cos(b - a))) > TURN_RAD:
                turned += 1
        plant.setReal([pv["wheel.left"], pv["wheel.right"]], nav.getReal([nv["wheel.left"], nv["wheel.right"]]))
        plant.doStep(t, H_S)
        t += H_S
        x, y, _ = plant.getReal([pv["pose.x"], pv["pose.y"], pv["pose.theta"]])
        least = min(least, plant.getReal([pv["clearance"]])[0])
        collided |= bool(plant.getBoolean([pv["collision"]])[0])
        if math.hypot(x - GOAL[0], y - GOAL[1]) <= REACH_M:
            arrived = True
            break
        if collided:
            break
    for f in (nav, plant):
        f.terminate()
        f.freeInstance()
    return arrived and not collided, t, least, steps, with_rep, turned


def eval_worlds():
    listing = ROOT / "tuner" / "sets" / "eval.list"
    for line in listing.read_text().splitlines():
        line = line.strip()
        if line.endswith(".world"):
            yield (listing.parent / line).resolve()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("gains")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("worlds", nargs="*")
    a = ap.parse_args()
    params = json.loads(pathlib.Path(a.gains).read_text())
    for s in a.set:
        name, value = s.split("=", 1)
        params[name] = float(value)
    worlds = [pathlib.Path(w) for w in a.worlds] or list(eval_worlds())
    totals = [0, 0, 0, 0, 0.0]
    for w in worlds:
        ok, t, least, steps, rep, turned = run(w, params)
        totals = [totals[0] + ok, totals[1] + steps, totals[2] + rep, totals[3] + turned, totals[4] + t]
        print(f"{w.stem:<12} {'reached' if ok else 'FAILED':<8} t {t:6.1f} s  least clearance {least:6.3f} m  "
              f"repulsive {rep / steps:6.1%} of steps, turns the middle goal in {turned / steps:6.1%}")
    n = len(worlds)
    print(f"{totals[0]}/{n} reached, mean t {totals[4] / n:.1f} s; repulsive force in {totals[2] / totals[1]:.1%} "
          f"of {totals[1]} steps, turning the middle goal by > 5 deg in {totals[3] / totals[1]:.1%}")
    sys.exit(0)


if __name__ == "__main__":
    main()
