#!/usr/bin/env bash
# Regenerates the interface tables in docs/src/interfaces.md from the variable tables
# (the packager's --interface-table output); the test command checks that they are current.
set -euo pipefail
cd "$(dirname "$0")/.."
table() { cargo run --release -q -p fmu-packager --bin package -- "$@"; }
nav=$(table --interface-table)
plant=$(table --plant-interface-table)
fmi3=$(table --interface-table --fmi-version 3)
NAV="$nav" PLANT="$plant" FMI3="$fmi3" python3 - <<'PY'
import os, re
path = "docs/src/interfaces.md"
text = open(path).read()
for marker, env in [("interface-table", "NAV"), ("plant-interface-table", "PLANT"),
                    ("fmi3-interface-table", "FMI3")]:
    begin, end = f"<!-- {marker}:begin -->\n", f"<!-- {marker}:end -->"
    pattern = re.escape(begin) + ".*?" + re.escape(end)
    table = os.environ[env].rstrip("\n") + "\n"
    text, n = re.subn(pattern, lambda _: begin + table + end, text, flags=re.S)
    assert n == 1, f"{path}: the markers of {marker} stand {n} times"
open(path, "w").write(text)
print(f"wrote the interface tables of {path}")
PY
