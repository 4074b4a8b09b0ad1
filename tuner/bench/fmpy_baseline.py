"""What a user would do without this project: drive KobukiNavigator.fmu through fmpy with a
plant and a lidar written in Python (numpy), and tune the six gains with scipy's
Nelder-Mead. Prints one JSON line: seconds per evaluated simulation, simulated seconds per
wall second. `cargo bench -p tuner --bench batch` runs it and reports the ratio.

The scenario is the paper's Fig. 4 (two 0.4 m boxes, start (0, 0, 0), goal (4, 0), 60 s
limit, success within 0.1 m), with a plant of the same structure as the Rust one: 5 ms
sub-steps, first-order motor lag (0.03 s), wheel saturation at 20 rad/s, the base's
acceleration limiter (0.5 m/s², 3.5 rad/s²), exact arcs; a 360-beam lidar at 10 Hz against
the boxes' edges.

usage: python fmpy_baseline.py FMU [--evals N]
"""

import argparse
import json
import math
import pathlib
import shutil
import sys
import time

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from scipy.optimize import minimize

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tests" / "python"))
from packaged import start_values  # noqa: E402 (the FMU's start values, read once)

# The Kobuki's wheel radius, wheel separation and body radius (m), its wheel-speed (rad/s)
# and acceleration limits (m/s², rad/s²): read from the navigator FMU's own parameters
# (`read_facts`). TAU: the wheels' motor lag (s), as the plant's.
R = L = RADIUS = WMAX = ACC = ALPHA = None
TAU = 0.03
DT, H, SCAN_PERIOD = 0.005, 0.05, 0.1
GOAL = (4.0, 0.0, 0.0)
BOXES = [(1.5, 0.7, 0.4, 0.4), (2.8, -0.7, 0.4, 0.4)]
BEAMS = 360
ANGLES = -math.pi + np.arange(BEAMS) * 2.0 * math.pi / BEAMS


def segments():
    segs = []
    for cx, cy, sx, sy in BOXES:
        c = [(cx - sx / 2, cy - sy / 2), (cx + sx / 2, cy - sy / 2), (cx + sx / 2, cy + sy / 2), (cx - sx / 2, cy + sy / 2)]
        segs += [(c[i], c[(i + 1) % 4]) for i in range(4)]
    a = np.array([s[0] for s in segs])
    b = np.array([s[1] for s in segs])
    return a, b


SEG_A, SEG_B = segments()


def scan(x, y, th):
    d = np.stack([np.cos(ANGLES + th), np.sin(ANGLES + th)], axis=1)  # beams × 2
    e = SEG_B - SEG_A  # segs × 2
    w = SEG_A - np.array([x, y])  # segs × 2
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[None, :, 0] * e[None, :, 1] - w[None, :, 1] * e[None, :, 0]) / den
        u = (w[None, :, 0] * d[:, None, 1] - w[None, :, 1] * d[:, None, 0]) / den
    hit = (den != 0) & (t > 0) & (u >= 0) & (u <= 1)
    r = np.where(hit, t, np.inf).min(axis=1)
    r[(r < 0.15) | (r > 12.0)] = np.inf
    return r


def clearance(x, y):
    best = np.inf
    for cx, cy, sx, sy in BOXES:
        dx = max(abs(x - cx) - sx / 2, 0.0)
        dy = max(abs(y - cy) - sy / 2, 0.0)
        best = min(best, math.hypot(dx, dy))
    return best - RADIUS


def read_facts(path):
    """Sets the robot's facts from the start values of the navigator FMU's parameters."""
    global R, L, RADIUS, WMAX, ACC, ALPHA
    s = start_values(path)
    R, L, RADIUS = s["robot.wheel_radius"], s["robot.wheel_separation"], s["robot.radius"]
    WMAX, ACC, ALPHA = s["limit.wheel_max"], s["limit.accel"], s["limit.alpha"]


class Navigator:
    def __init__(self, path):
        self.md = read_model_description(path)
        self.dir = extract(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.inputs = [self.vr[n] for n in ("odom.x", "odom.y", "odom.theta", "goal.x", "goal.y", "goal.theta")]
        self.inputs += [self.vr[f"lidar.range[{k}]"] for k in range(1, BEAMS + 1)]
        self.outputs = [self.vr["wheel.left"], self.vr["wheel.right"]]

    def simulate(self, gains):
        """One closed-loop run; returns (cost, simulated seconds)."""
        s = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir, modelIdentifier="KobukiNavigator", instanceName="baseline")
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        names = ["k_rho", "k_alpha", "k_beta", "zeta", "eta", "q_star"]
        s.setReal([self.vr[n] for n in names], list(gains))
        s.enterInitializationMode()
        s.exitInitializationMode()
        x = y = th = 0.0
        wl = wr = 0.0
        v = om = 0.0
        cmd = (0.0, 0.0)
        ranges = scan(x, y, th)
        t = 0.0
        cost = None
        steps = int(round(60.0 / H))
        for n in range(steps + 1):
            t = n * H
            if n % int(round(SCAN_PERIOD / H)) == 0:
                ranges = scan(x, y, th)
            s.setReal(self.inputs, [x, y, th, *GOAL, *ranges.tolist()])
            s.doStep(currentCommunicationPoint=t, communicationStepSize=H)
            cmd = s.getReal(self.outputs)
            if clearance(x, y) < 0.0:
                cost = 100.0
                break
            if math.hypot(x - GOAL[0], y - GOAL[1]) <= 0.1:
                cost = t
                break
            for _ in range(int(round(H / DT))):
                cl, cr = (max(-WMAX, min(WMAX, c)) for c in cmd)
                wl += (cl - wl) * (1 - math.exp(-DT / TAU))
                wr += (cr - wr) * (1 - math.exp(-DT / TAU))
                vd, wd = R * (wl + wr) / 2, R * (wr - wl) / L
                v += max(-ACC * DT, min(ACC * DT, vd - v))
                om += max(-ALPHA * DT, min(ALPHA * DT, wd - om))
                if abs(om) > 1e-9:
                    x += v / om * (math.sin(th + om * DT) - math.sin(th))
                    y -= v / om * (math.cos(th + om * DT) - math.cos(th))
                else:
                    x += v * DT * math.cos(th)
                    y += v * DT * math.sin(th)
                th = math.atan2(math.sin(th + om * DT), math.cos(th + om * DT))
        s.terminate()
        s.freeInstance()
        if cost is None:
            cost = 60.0 + math.hypot(x - GOAL[0], y - GOAL[1])
        return cost, t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("fmu")
    ap.add_argument("--evals", type=int, default=6)
    a = ap.parse_args()
    nav = Navigator(a.fmu)
    read_facts(a.fmu)
    sims = []

    def objective(g):
        k_rho, k_alpha, k_beta, zeta, eta, q_star = g
        if not (k_rho > 0 and k_beta < 0 and k_alpha > k_rho and zeta >= 0 and eta >= 0 and q_star > 0):
            return 1e3
        t0 = time.perf_counter()
        cost, sim_t = nav.simulate(g)
        sims.append((time.perf_counter() - t0, sim_t))
        return cost

    x0 = [0.5, 1.5, -0.3, 0.5, 0.5, 1.0]
    minimize(objective, x0, method="Nelder-Mead", options={"maxfev": a.evals})
    shutil.rmtree(nav.dir, ignore_errors=True)
    wall = sum(w for w, _ in sims)
    simulated = sum(s for _, s in sims)
    print(json.dumps({
        "simulations": len(sims),
        "seconds_per_simulation": wall / len(sims),
        "simulated_s_per_wall_s": simulated / wall,
    }))


if __name__ == "__main__":
    sys.exit(main())
