#!/usr/bin/env bash
# Runs the project's benchmarks and writes docs/src/benchmarks.md: one table, each figure
# beside a baseline measured in the same run, with the machine, the date and the commit.
#
#   bash scripts/bench.sh            # every benchmark (about 15 minutes on 2 cores)
#   bash scripts/bench.sh --quick    # shorter criterion runs, for a first look
#
# Needs the packaged FMUs (cargo run --release -p fmu --bin package) and, for the ROS 2
# latency and the Python baseline, the test command's venv (bash scripts/test.sh) with scipy.
set -euo pipefail
cd "$(dirname "$0")/.."

crit=()
if [ "${1:-}" = "--quick" ]; then
  crit=(--warm-up-time 1 --measurement-time 2)
fi
out=target/bench
rm -rf "$out" target/criterion
mkdir -p "$out"

if [ ! -f target/fmu/KobukiNavigator.fmu ]; then
  cargo run --release -q -p fmu --bin package
fi
if [ -x target/venv/bin/python ] && ! target/venv/bin/python -c "import scipy" 2>/dev/null; then
  target/venv/bin/pip install -q --disable-pip-version-check scipy
fi

for b in "navigator step" "fmu-adapters fmu_step" "models raycast" "tuner escape"; do
  set -- $b
  echo "==> cargo bench -p $1 --bench $2" >&2
  cargo bench -q -p "$1" --bench "$2" -- "${crit[@]}" >"$out/$2.txt" 2>&1
done
echo "==> cargo bench -p tuner --features fmu-backend --bench batch" >&2
cargo bench -q -p tuner --features fmu-backend --bench batch >"$out/batch.txt" 2>&1
echo "==> cargo bench -p kobuki-ros2 --bench latency" >&2
cargo bench -q -p kobuki-ros2 --bench latency >"$out/latency.txt" 2>&1
if [ -x target/venv/bin/python ] && target/venv/bin/python -c "import rclpy" 2>/dev/null; then
  echo "==> fmu/ros2/benches/latency_rclpy.py (rclpy over Fast DDS as the robot)" >&2
  target/venv/bin/python fmu/ros2/benches/latency_rclpy.py >"$out/latency_rclpy.txt" 2>&1
fi

python3 scripts/bench_page.py target/criterion "$out" >docs/src/benchmarks.md
echo "wrote docs/src/benchmarks.md" >&2
