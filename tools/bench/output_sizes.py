#!/usr/bin/env python3
"""Measures what real runs write, per file kind, to calibrate the budget
estimate (engine/src/run/run_budget.cpp).

    output_sizes.py ARCMAS_CLI RUN... [--work DIR]

Each RUN is SCENARIO.yaml,ARCHITECTURE.yaml[,key=value...] (the values as
--set takes them). Every run is made at levels full and metrics with
compression none, gzip and zstd, and the script prints per run and file
kind the lines written, the bytes and the bytes per line (for
trajectory.csv also per value and per label, from the plain file's
columns). The constants of run_budget.cpp are these figures, rounded, for
the runs its comment lists; run it again after a change to a writer or to
a shipped plugin's records.
Python 3 standard library only.
"""
import argparse
import gzip
import pathlib
import subprocess
import sys
import tempfile

OUTPUTS = [("full", "none"), ("full", "gzip"), ("full", "zstd"), ("metrics", "none"), ("metrics", "zstd")]


def kind_of(rel):
    name = rel.split(".")[0]
    if name == "trajectory":
        return "trajectory"
    if name.startswith("agents/"):
        return "agents"
    if name.startswith("llm/"):
        return "cassette"
    return name


def lines_of(path):
    if path.suffix == ".gz":
        return gzip.open(path, "rb").read().count(b"\n")
    if path.suffix == ".zst":
        return subprocess.run(["zstd", "-dc", str(path)], capture_output=True, check=True).stdout.count(b"\n")
    return path.read_bytes().count(b"\n")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("cli")
    ap.add_argument("runs", nargs="+", metavar="RUN")
    ap.add_argument("--work")
    args = ap.parse_args()
    work = pathlib.Path(args.work or tempfile.mkdtemp(prefix="arcmas-sizes-"))
    for run in args.runs:
        scenario, arch, *extra = run.split(",")
        for level, codec in OUTPUTS:
            out = work / f"{pathlib.Path(scenario).stem}-{pathlib.Path(arch).stem}-{len(extra)}-{level}-{codec}"
            cmd = [args.cli, "-q", "run", scenario, arch,
                   "--out", str(out), "--force", "--set", f"outputs.level={level}",
                   "--set", f"outputs.compression={codec}"]
            for e in extra:
                cmd += ["--set", e]
            if subprocess.run(cmd, stdout=subprocess.DEVNULL).returncode != 0:
                sys.exit(f"failed: {' '.join(cmd)}")
            kinds = {}
            for f in sorted(out.rglob("*")):
                if not f.is_file():
                    continue
                rel = f.relative_to(out).as_posix()
                k = kind_of(rel)
                n, b = kinds.get(k, (0, 0))
                kinds[k] = (n + lines_of(f), b + f.stat().st_size)
            print(f"{pathlib.Path(scenario).stem} {pathlib.Path(arch).stem} {' '.join(extra)} {level} {codec}")
            for k, (n, b) in sorted(kinds.items()):
                print(f"  {k:14} {n:8} lines {b:10} bytes {b / max(n, 1):9.1f} per line")
            plain = out / "trajectory.csv"
            if plain.exists():
                rows = plain.read_text().splitlines()
                header = rows[0].split(",")
                labels = [i for i, h in enumerate(header) if h.endswith("_winner") or h.endswith("_conditioned")]
                total = label_bytes = 0
                for row in rows[1:]:
                    cells = row.split(",")
                    total += len(row) + 1
                    label_bytes += sum(len(cells[i]) + 1 for i in labels)
                values = (len(header) - len(labels)) * (len(rows) - 1)
                print(f"  trajectory: {len(header) - len(labels)} values, {len(labels)} labels a row; "
                      f"{(total - label_bytes) / values:.2f} bytes a value, "
                      f"{label_bytes / max(1, len(labels) * (len(rows) - 1)):.2f} a label")


if __name__ == "__main__":
    main()
