#!/usr/bin/env bash
# The project's whole test suite, as the README states it and CI runs it:
#   1. installs what the tests need when it is missing (libclang-dev for fmi-sys's bindgen,
#      slurm-wlm and munge for the Slurm test, a Python venv in target/venv with fmpy,
#      libcosimpy, pytest and the ROS 2 wheels: rclpy over Fast DDS and the message packages),
#   2. builds the workspace and packages target/fmu/KobukiNavigator.fmu,
#   3. checks the documents (no dates, hashes or history in README.md, the guide or code
#      comments; the layout drawn in docs/src/architecture.md against the workspace; no
#      unused dependency; the API docs without a rustdoc warning) and builds the guide with mdBook (installed by
#      cargo when missing),
#   4. runs the Rust tests (unit tests, the packaged FMU through the `fmi` crate, the
#      guide's generated tables, and the ROS 2 node as a child process over DDS on loopback),
#   5. runs the Python tests (fmpy, libcosim, SSP, Slurm, rclpy against the node, the
#      guide's examples) against the
#      same packaged FMU.
# Exits non-zero when anything fails, or when pytest collects no test.
set -euo pipefail
cd "$(dirname "$0")/.."

say() { printf '\n==> %s\n' "$*"; }

# Debian packages the tests need, installed when missing and this runs as root:
#   libclang-dev      bindgen, for the `fmi` importer's fmi-sys (the tests' FMU loader);
#   slurm-wlm, munge  a real single-node Slurm for the sharded-eval test.
need=()
if ! dpkg -s libclang-dev >/dev/null 2>&1 && ! ls /usr/lib/llvm-*/lib/libclang.so >/dev/null 2>&1; then
  need+=(libclang-dev)
fi
for exe in slurmctld:slurm-wlm munged:munge; do
  if ! command -v "${exe%%:*}" >/dev/null && [ ! -x "/usr/sbin/${exe%%:*}" ]; then
    need+=("${exe#*:}")
  fi
done
if [ "${#need[@]}" -gt 0 ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    say "installing ${need[*]}"
    DEBIAN_FRONTEND=noninteractive apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
  elif [[ " ${need[*]} " == *" libclang-dev "* ]]; then
    echo "error: libclang is missing; install it (Debian: sudo apt-get install libclang-dev)" >&2
    exit 1
  else
    echo "note: ${need[*]} missing and not root: the Slurm test will be skipped" >&2
  fi
fi

VENV=${KOBUKI_VENV:-target/venv}
if ! "$VENV/bin/python" -c "import fmpy, libcosimpy, pytest, rclpy, visualization_msgs.msg, mcap_ros2, rosbags" >/dev/null 2>&1; then
  say "creating the Python venv $VENV (fmpy, libcosimpy, pytest, the ROS 2 wheels)"
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q --disable-pip-version-check -r tests/python/requirements.txt
fi

say "the documents: README.md and the guide (scripts/check_docs.py, mdbook build docs)"
python3 scripts/check_docs.py
mdbook=$(command -v mdbook || echo "${CARGO_HOME:-$HOME/.cargo}/bin/mdbook")
if [ ! -x "$mdbook" ]; then
  say "installing mdBook (cargo install mdbook --locked)"
  cargo install -q mdbook --locked --version '^0.5' --no-default-features --features search
fi
"$mdbook" build docs

say "the layout: docs/src/architecture.md against the workspace (scripts/architecture.py)"
python3 scripts/architecture.py --check
say "no unused dependency (scripts/check_deps.py)"
python3 scripts/check_deps.py

say "formatting and lints (cargo fmt --check, clippy -D warnings)"
cargo fmt --all --check
cargo clippy --release --workspace --all-targets -q -- -D warnings
# The main job's own build: the tuner without the fmu-backend feature that the workspace
# build above unifies in.
cargo clippy --release -p tuner --all-targets -q -- -D warnings

say "the API docs (cargo doc, warnings denied)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps -q

say "building the workspace"
cargo build --release --workspace --all-targets

say "packaging target/fmu/KobukiNavigator.fmu"
cargo run --release -q -p fmu-packager --bin package

say "Rust tests"
cargo test --release --workspace --all-targets
cargo test --release --workspace --doc

say "Python tests (fmpy, libcosim, SSP, Slurm, rclpy over Fast DDS)"
set +e
"$VENV/bin/python" -m pytest tests/python -q -rs -p no:cacheprovider
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "error: pytest collected no tests" >&2
  exit 1
fi
exit "$rc"
