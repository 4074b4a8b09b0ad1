"""Fails when a workspace crate declares a dependency it does not use.

A `[dependencies]` entry must be named in the crate's own code (`src/`, `build.rs`): one
that only its tests use belongs in `[dev-dependencies]`. A `[dev-dependencies]` entry must
be named in the crate's tests, benchmarks, examples or code. "Named" is the crate's
identifier (`fmu-importer` is `fmu_importer`) followed by `::`, in a `use`, or as a macro
(`name!`). A dependency that is linked for what it enables, not named (argmin-math, whose
features implement argmin's traits for `Vec<f64>`), is listed with the reason under
`[package.metadata.cargo-machete] ignored`, the key cargo-machete reads.

    python3 scripts/check_deps.py      # exit 1, one line per unused dependency

Run by scripts/test.sh.
"""

import json
import pathlib
import re
import subprocess
import sys
import tomllib

ROOT = pathlib.Path(__file__).resolve().parent.parent


def sources(folder, parts):
    for part in parts:
        p = folder / part
        if p.is_file():
            yield p
        elif p.is_dir():
            yield from sorted(p.rglob("*.rs"))


def names(ident, text):
    return re.search(rf"(?<![\w:]){ident}(::|!|\s*;|\s+as\b|\s*\{{)", text) or \
        re.search(rf"\buse\s+{ident}\b|\bextern\s+crate\s+{ident}\b", text)


def main():
    meta = json.loads(subprocess.run(
        ["cargo", "metadata", "--no-deps", "--format-version", "1", "--offline"],
        cwd=ROOT, check=True, capture_output=True, text=True).stdout)
    findings = []
    for p in meta["packages"]:
        manifest = pathlib.Path(p["manifest_path"])
        folder = manifest.parent
        toml = tomllib.loads(manifest.read_text())
        ignored = set(toml.get("package", {}).get("metadata", {})
                      .get("cargo-machete", {}).get("ignored", []))
        code = "\n".join(f.read_text() for f in sources(folder, ["src", "build.rs"]))
        extra = "\n".join(f.read_text() for f in sources(folder, ["tests", "benches", "examples"]))
        for d in p["dependencies"]:
            if d["name"] in ignored:
                continue
            ident = (d.get("rename") or d["name"]).replace("-", "_")
            rel = manifest.relative_to(ROOT)
            if d["kind"] is None and not names(ident, code):
                where = "its tests only: make it a dev-dependency" if names(ident, extra) else "nowhere"
                findings.append(f"{rel}: dependency `{d['name']}` is used {where}")
            elif d["kind"] == "dev" and not names(ident, code + extra):
                findings.append(f"{rel}: dev-dependency `{d['name']}` is used nowhere")
    for f in findings:
        print(f"error: {f}", file=sys.stderr)
    if not findings:
        print(f"dependencies: every one of the {len(meta['packages'])} crates uses what it declares")
    sys.exit(1 if findings else 0)


if __name__ == "__main__":
    main()
