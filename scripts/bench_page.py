"""Renders docs/src/benchmarks.md from one run of scripts/bench.sh.

Arguments: the criterion folder and the folder holding the custom benches' output. Every
figure is printed beside a baseline from the same run; nothing is carried over from
another run.
"""

import datetime
import json
import os
import platform
import re
import subprocess
import sys

CRIT, OUT = sys.argv[1], sys.argv[2]


def median_s(group, bench):
    """A criterion benchmark's median, in seconds."""
    path = os.path.join(CRIT, group, bench, "new", "estimates.json")
    with open(path) as f:
        return json.load(f)["median"]["point_estimate"] * 1e-9


def us(s):
    return f"{s * 1e6:.3f} µs" if s < 1e-5 else f"{s * 1e6:.1f} µs"


def find(name, pattern):
    if not os.path.exists(os.path.join(OUT, name)):
        return None
    with open(os.path.join(OUT, name)) as f:
        text = f.read()
    m = re.search(pattern, text)
    return m.groups() if m else None


def medians_by_rate(name, label):
    """The median latency [ms] of each node rate in `name`'s lines `node at R Hz<label>: …`."""
    out = {}
    if os.path.exists(os.path.join(OUT, name)):
        with open(os.path.join(OUT, name)) as f:
            for line in f:
                m = re.search(r"node at\s+([\d.]+) Hz" + label + r": .*?median\s+([\d.]+) ms", line)
                if m:
                    out[float(m.group(1))] = float(m.group(2))
    return out


def machine():
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            names = [l.split(":", 1)[1].strip() for l in f if l.startswith("model name")]
        if names:
            cpu = names[0]
    except OSError:
        pass
    mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    return f"{os.cpu_count()} cores ({cpu}), {mem:.0f} GiB"


def commit():
    rev = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], capture_output=True,
                         text=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--",
                            ".", ":(exclude)docs/src/benchmarks.md"],
                           capture_output=True, text=True).stdout.strip()
    return rev + (" with uncommitted changes" if dirty else "")


def rustc():
    return subprocess.run(["rustc", "--version"], capture_output=True, text=True).stdout.strip()


rows = []


def time_ratio(a, b):
    """A wall time `a` against its baseline `b`: the ratio, and how many times sooner."""
    return f"{a / b:.2f}× ({b / a:.2f}× sooner)"


def crit_row(what, fig, base, base_what):
    try:
        a, b = median_s(*fig), median_s(*base)
    except OSError:
        return
    rows.append((what, us(a), base_what, us(b), f"{a / b:.2f}×"))


crit_row("navigator step, 360 beams, 4 obstacle clusters, held scan, filter fast path",
         ("navigator", "step_360_beams"), ("navigator", "bare_scan_loop_360_beams"),
         "bare loop over the same 360 beams")
crit_row("the same step, filter off", ("navigator", "step_360_beams_filter_off"),
         ("navigator", "bare_scan_loop_360_beams"), "bare loop")
crit_row("navigator step from rest (new escape map), the acceleration rows bind",
         ("navigator", "step_360_beams_active_filter"), ("navigator", "step_360_beams"),
         "the held-scan step")
for case, what in [("active_solve", "limits bind, safety rows hold"),
                   ("active_solve_safety_binding_feasible",
                    "a safety row binds, the rows admit a command"),
                   ("active_solve_safety_binding", "a safety row must give way (Clarabel)")]:
    crit_row(f"QP filter alone: {what}", ("filter", case), ("filter", "fast_path"),
             "filter fast path")
crit_row("one step through the FMI shell, in-process", ("fmu", "do_step_360_beams"),
         ("fmu", "navigator_step_360_beams"), "the navigator's step alone")
crit_row("`fmi2DoStep` through the C ABI", ("c_layer", "fmi2DoStep"),
         ("fmu", "navigator_step_360_beams"), "the navigator's step alone")
crit_row("`fmi3DoStep` through the C ABI", ("c_layer", "fmi3DoStep"),
         ("c_layer", "fmi2DoStep"), "`fmi2DoStep`")
crit_row("`fmi3SetFloat64` of the 360-range array", ("c_layer", "fmi3SetFloat64_scan_array"),
         ("c_layer", "fmi2SetReal_360_ranges"), "`fmi2SetReal` of 360 ranges")
ray = [d for d in os.listdir(CRIT) if d.startswith("raycast_barn_world_10")] if os.path.isdir(CRIT) else []
if ray:
    g = ray[0]
    n = g.rsplit("_", 2)[-2]
    crit_row(f"lidar scan, 360 beams, BARN world 10 ({n} cylinders), angular sweep",
             (g, "sweep_scan_360_beams"), (g, "brute_force_360_beams"),
             "brute force (every beam × every cylinder)")
    crit_row("the same sweep", (g, "sweep_scan_360_beams"), (g, "grid_cast_360_beams"),
             "uniform grid, one cast per beam")
    crit_row("the sweep alone (`RayCaster::scan`, without the scan's pose, noise and "
             "range limits)", (g, "sweep_culled_360_beams"), (g, "sweep_baseline_360_beams"),
             "a sweep over every circle, no culling")
    crit_row("the same sweep from 10 poses along the BARN path",
             (g, "sweep_culled_360_beams_x10_poses_on_the_path"),
             (g, "sweep_baseline_360_beams_x10_poses_on_the_path"),
             "a sweep over every circle, no culling")
crit_row("navigator step while escaping the U-trap (mean over the episode)",
         ("escape", "step_escaping"), ("escape", "step_plain_same_inputs"),
         "the plain step on the same inputs")
crit_row("one full replan on the U-trap map", ("escape", "replan"),
         ("escape", "step_plain_same_inputs"), "the plain step")
crit_row("one new scan mapped by the escape (mean over the U-trap episode's scans)",
         ("escape", "map_scan"), ("escape", "step_plain_same_inputs"), "the plain step")

b1 = find("batch.txt", r"1 thread\(s\): ([\d.]+) s wall.*?([\d.]+) simulated s per wall s")
b2 = find("batch.txt", r"2 thread\(s\): ([\d.]+) s wall.*?([\d.]+) simulated s per wall s")
if b1 and b2:
    rows.append(("training set batch, default gains, 2 threads: simulated s per wall s",
                 f"{float(b2[1]):,.0f}", "the same batch on 1 thread", f"{float(b1[1]):,.0f}",
                 f"{float(b2[1]) / float(b1[1]):.2f}×"))
bg = find("batch.txt", r"escape\.clear_depth = 0: ([\d.]+) s wall.*?([\d.]+) simulated s per wall s")
if b1 and bg:
    rows.append(("the same batch, 1 thread, `escape.clear_depth` = 0 (a map that only grows): "
                 "simulated s per wall s", f"{float(bg[1]):,.0f}",
                 "clearing whole beams (the default)", f"{float(b1[1]):,.0f}",
                 f"{float(bg[1]) / float(b1[1]):.2f}×"))
if os.path.exists(os.path.join(OUT, "batch_vs.txt")):
    with open(os.path.join(OUT, "batch_vs.txt")) as f:
        text = f.read()
    rev = re.search(r"baseline commit: (\w+)", text).group(1)
    rounds = re.split(r"== round \d+: ", text)[1:]
    rates = {"baseline": [], "this tree": []}
    for r in rounds:
        who = "baseline" if r.startswith("baseline") else "this tree"
        m = re.search(r"1 thread\(s\): ([\d.]+) s wall.*?([\d.]+) simulated s per wall s", r)
        if m:
            rates[who].append((float(m.group(1)), float(m.group(2))))
    if rates["baseline"] and rates["this tree"]:
        med = lambda v, k: sorted(x[k] for x in v)[len(v) // 2]
        a, b = med(rates["this tree"], 1), med(rates["baseline"], 1)
        rows.append(("training set batch, default gains, 1 thread: simulated s per wall s "
                     "(median of 3 runs in turn)", f"{a:,.0f}", f"the batch bench of {rev}",
                     f"{b:,.0f}", f"{a / b:.2f}×"))
        a, b = med(rates["this tree"], 0), med(rates["baseline"], 0)
        rows.append(("the same batch: wall time, each commit with its own default gains",
                     f"{a:.3f} s", f"the batch bench of {rev}", f"{b:.3f} s",
                     time_ratio(a, b)))
# The Fig. 4 figures are medians of three rounds run in turn; each ratio is the median of
# the rounds' ratios, as the bench prints it.
rs = find("batch.txt", r"in-process: ([\d.]+) ms")
py = find("batch.txt", r"Python \+ fmpy \+ scipy Nelder-Mead, Fig\. 4: ([\d.]+) ms")
py_ratio = find("batch.txt", r"ratio baseline / in-process: ([\d.]+)x")
if rs and py and py_ratio:
    rows.append(("one Fig. 4 simulation, in-process (median of 3 rounds in turn)",
                 f"{float(rs[0]):.2f} ms",
                 "the same in Python: fmpy, a numpy plant and lidar", f"{float(py[0]):.1f} ms",
                 f"{1.0 / float(py_ratio[0]):.4f}× ({float(py_ratio[0]):.0f}× faster)"))
fm = find("batch.txt", r"through the fmi crate: ([\d.]+) ms \(([\d.]+)x in-process\)")
if rs and fm:
    rows.append(("one Fig. 4 simulation, packaged FMU through the `fmi` crate",
                 f"{float(fm[0]):.2f} ms", "in-process", f"{float(rs[0]):.2f} ms",
                 f"{float(fm[1]):.2f}×"))
t2, t1 = (find("tune.txt", rf"tune on {n} thread\(s\): ([\d.]+) s wall") for n in (2, 1))
if t1 and t2:
    a, b = float(t2[0]), float(t1[0])
    rows.append(("the default `tune` (the README's main job after the build), 2 threads: wall "
                 "time, the same gains", f"{a:.1f} s", "the same tune on 1 thread", f"{b:.1f} s",
                 time_ratio(a, b)))
lat = medians_by_rate("latency.txt", "")
if 20.0 in lat and 200.0 in lat:
    rows.append(("ROS 2 node, 20 Hz: scan published → slower Twist received, median",
                 f"{lat[20.0]:.1f} ms", "the node at 200 Hz", f"{lat[200.0]:.1f} ms",
                 f"{lat[20.0] / lat[200.0]:.2f}×"))
rclpy_lat = medians_by_rate("latency_rclpy.txt", ", rclpy robot")
tick = {}
if os.path.exists(os.path.join(OUT, "latency_rclpy.txt")):
    with open(os.path.join(OUT, "latency_rclpy.txt")) as f:
        text = f.read()
    for key, pattern in (("plain", r"node at\s+20\.0 Hz, rclpy robot: .*?\n\s+node's own figures: .*?tick cost: mean [\d.]+ us, median ([\d.]+) us"),
                         ("record", r"node's own figures, --record: .*?tick cost: mean [\d.]+ us, median ([\d.]+) us"),
                         ("record_mean", r"node's own figures, --record: .*?tick cost: mean ([\d.]+) us"),
                         ("recording", r"node's own figures, --record: .*?recording in the tick: mean ([\d.]+) us")):
        m = re.search(pattern, text, re.S)
        if m:
            tick[key] = float(m.group(1))
if "plain" in tick and "record" in tick:
    rows.append(("ROS 2 node tick at 20 Hz with `--record`, median", f"{tick['record']:.0f} µs",
                 "the same without recording", f"{tick['plain']:.0f} µs", f"{tick['record'] / tick['plain']:.2f}×"))
if "record_mean" in tick and "recording" in tick:
    rows.append(("ROS 2 node tick at 20 Hz with `--record`: its recording (encode, queue), mean",
                 f"{tick['recording']:.1f} µs", "the whole tick, mean", f"{tick['record_mean']:.0f} µs",
                 f"{tick['recording'] / tick['record_mean']:.3f}×"))
for rate in (20.0, 200.0):
    if rate in rclpy_lat and rate in lat:
        rows.append((f"ROS 2 node, {rate:.0f} Hz, rclpy (Fast DDS) as the robot, median",
                     f"{rclpy_lat[rate]:.1f} ms", "ros2-client as the robot", f"{lat[rate]:.1f} ms",
                     f"{rclpy_lat[rate] / lat[rate]:.2f}×"))

print("# Benchmarks\n")
print("<!-- Generated by scripts/bench.sh; do not edit. -->\n")
print(f"Measured on {machine()}, {datetime.date.today().isoformat()}, commit {commit()}, "
      f"{rustc()}. Criterion medians; every baseline was measured in the same run.\n")
print("| benchmark | median | baseline, same run | baseline median | ratio |")
print("|---|---|---|---|---|")
for r in rows:
    print("| " + " | ".join(r) + " |")
print("""
Run them with `bash scripts/bench.sh` (`--quick` for shorter criterion runs). Each line
comes from one bench target:

- `cargo bench -p navigator --bench step`: the navigator's step and the QP filter alone;
- `cargo bench -p fmu-adapters --bench fmu_step`: the step through the FMI shell and the C ABI;
- `cargo bench -p models --bench raycast`: the simulated lidar in a BARN world;
- `cargo bench -p tuner --bench escape`: the step while escaping a local minimum, a replan
  and the mapping of a scan;
- `cargo bench -p tuner --features fmu-backend --bench batch`: batch throughput, and the
  same simulation done the way a user would without this project
  (`tuner/bench/fmpy_baseline.py`: fmpy with a numpy plant and lidar, tuned by scipy's
  Nelder–Mead);
- `tuner tune --threads N`: the default tune, timed by the script on 2 threads and on 1,
  which must choose the same gains;
- `bash scripts/bench.sh --vs REV`: the batch bench of commit REV, built and run in turn
  with this tree's (each commit runs its own training set with its own default gains);
- `cargo bench -p ros2-node --bench latency`: the ROS 2 node over DDS on loopback.
- `ros2/node/benches/latency_rclpy.py`: the same protocol with rclpy over Fast DDS as the robot.""")
