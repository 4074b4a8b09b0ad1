#!/usr/bin/env bash
# Runs the project's benchmarks and writes docs/src/benchmarks.md: one table, each figure
# beside a baseline measured in the same run, with the machine, the date and the commit.
#
#   bash scripts/bench.sh            # every benchmark (about 18 minutes on 2 cores)
#   bash scripts/bench.sh --quick    # shorter criterion runs, for a first look
#   bash scripts/bench.sh --vs REV   # also the batch against commit REV's, run in turn
#
# Needs the packaged FMUs (cargo run --release -p fmu-packager --bin package) and, for the ROS 2
# latency and the Python baseline, the test command's venv (bash scripts/test.sh) with scipy.
# `--vs` builds REV's batch bench in target/bench-vs (a git worktree and its own target
# folder, kept for the next run: the first build takes several minutes), then runs REV's and
# this tree's in turn, three times each, so that drift of the machine affects both alike.
set -euo pipefail
cd "$(dirname "$0")/.."

crit=()
vs=""
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) crit=(--warm-up-time 1 --measurement-time 2) ;;
    --vs) vs="${2:?--vs needs a commit}"; shift ;;
    *) echo "bench.sh: unknown argument '$1' (expected --quick or --vs REV)" >&2; exit 2 ;;
  esac
  shift
done
out=target/bench
rm -rf "$out" target/criterion
mkdir -p "$out"

if [ ! -f target/fmu/KobukiNavigator.fmu ]; then
  cargo run --release -q -p fmu-packager --bin package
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
if [ -n "$vs" ]; then
  rev=$(git rev-parse --verify "$vs^{commit}")
  src=target/bench-vs/src
  if [ -d "$src" ]; then
    git -C "$src" checkout -q --detach "$rev"
  else
    git worktree prune # forgets a worktree whose folder went with target/
    git worktree add -q --detach "$src" "$rev"
  fi
  echo "==> the batch bench of $(git rev-parse --short=12 "$rev"), built in $src" >&2
  base_bin=$(cd "$src" && CARGO_TARGET_DIR="$PWD/../target" cargo bench -q -p tuner \
    --bench batch --no-run --message-format=json |
    python3 -c 'import json, sys
for l in sys.stdin:
    m = json.loads(l)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == "batch":
        print(m["executable"])')
  {
    echo "baseline commit: $(git rev-parse --short=12 "$rev")"
    for round in 1 2 3; do
      echo "== round $round: baseline"
      "$base_bin" | grep "thread(s)"
      echo "== round $round: this tree"
      cargo bench -q -p tuner --features fmu-backend --bench batch 2>/dev/null | grep "thread(s)"
    done
  } >"$out/batch_vs.txt"
fi
echo "==> the default tune, on 2 threads and on 1" >&2
cargo build --release -q -p tuner --bin tuner
for threads in 2 1; do
  t0=$(date +%s.%N)
  target/release/tuner tune --threads "$threads" --out "$out/tune-$threads" \
    >"$out/tune-$threads.log" 2>&1
  t1=$(date +%s.%N)
  echo "tune on $threads thread(s): $(python3 -c "print(f'{$t1 - $t0:.1f}')") s wall" >>"$out/tune.txt"
done
# The tuned gains must not depend on the thread count.
if ! cmp -s "$out/tune-2/gains.json" "$out/tune-1/gains.json"; then
  echo "bench.sh: the default tune chose different gains on 2 threads and on 1" >&2
  exit 1
fi
echo "==> cargo bench -p ros2-node --bench latency" >&2
cargo bench -q -p ros2-node --bench latency >"$out/latency.txt" 2>&1
if [ -x target/venv/bin/python ] && target/venv/bin/python -c "import rclpy" 2>/dev/null; then
  echo "==> ros2/node/benches/latency_rclpy.py (rclpy over Fast DDS as the robot)" >&2
  target/venv/bin/python ros2/node/benches/latency_rclpy.py >"$out/latency_rclpy.txt" 2>&1
fi

python3 scripts/bench_page.py target/criterion "$out" >docs/src/benchmarks.md
echo "wrote docs/src/benchmarks.md" >&2
