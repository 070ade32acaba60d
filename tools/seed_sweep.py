#!/usr/bin/env python3
"""Run one scenario and architecture over several seeds and tabulate metrics.

    tools/seed_sweep.py SCENARIO.yaml ARCHITECTURE.yaml --seeds 1-8 [--out DIR]
                        [--metrics T_min,hours_T_below_0,...] [--jobs 2] [-- EXTRA ARGS]

Each seed runs as `arcmas run ... --seed N --out DIR/seed-N -q --force`
(arguments after `--` are passed on, e.g. `--set duration=6h`). The table
has one row per seed and a last row with the median; every number is the
one in that run's metrics.json. Standard library only.
"""
import argparse
import concurrent.futures
import json
import pathlib
import shutil
import statistics
import subprocess
import sys

DEFAULT_METRICS = "T_min,hours_T_below_0,hours_C_above_1000,hours_C_above_3000,heater_kWh,fan_hours"


def parse_seeds(text):
    seeds = []
    for part in text.split(","):
        if "-" in part:
            lo, hi = part.split("-", 1)
            seeds.extend(range(int(lo), int(hi) + 1))
        elif part:
            seeds.append(int(part))
    return seeds


def find_cli():
    here = pathlib.Path(__file__).resolve().parent.parent
    for candidate in (here / "build" / "release" / "bin" / "arcmas", shutil.which("arcmas")):
        if candidate and pathlib.Path(candidate).exists():
            return str(candidate)
    sys.exit("seed_sweep: cannot find the arcmas CLI (build it, or put it on PATH)")


def main():
    argv = sys.argv[1:]
    extra = []
    if "--" in argv:
        extra = argv[argv.index("--") + 1:]
        argv = argv[:argv.index("--")]
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("architecture")
    parser.add_argument("--seeds", default="1-8", help="e.g. 1-8 or 3,5,11 (default 1-8)")
    parser.add_argument("--out", default="runs/sweep", help="parent folder of the run directories")
    parser.add_argument("--metrics", default=DEFAULT_METRICS, help="comma-separated metric names")
    parser.add_argument("--jobs", type=int, default=2, help="runs at once (default 2)")
    parser.add_argument("--cli", default=None, help="the arcmas executable")
    args = parser.parse_args(argv)

    cli = args.cli or find_cli()
    seeds = parse_seeds(args.seeds)
    names = [m for m in args.metrics.split(",") if m]
    out = pathlib.Path(args.out)

    def run(seed):
        run_dir = out / f"seed-{seed}"
        cmd = [cli, "run", args.scenario, args.architecture, "--seed", str(seed), "--out", str(run_dir),
               "-q", "--force"] + extra
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            raise RuntimeError(f"seed {seed}: exit {done.returncode}: {done.stderr.strip()}")
        return seed, json.loads((run_dir / "metrics.json").read_text())

    results = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        for seed, metrics in pool.map(run, seeds):
            results[seed] = metrics
            print(f"seed {seed} done", file=sys.stderr)

    width = max(10, *(len(n) for n in names))
    print("seed  " + "  ".join(f"{n:>{width}}" for n in names))
    for seed in seeds:
        print(f"{seed:>4}  " + "  ".join(f"{results[seed].get(n, float('nan')):>{width}.4g}" for n in names))
    medians = [statistics.median(results[s][n] for s in seeds) for n in names]
    print(" med  " + "  ".join(f"{m:>{width}.4g}" for m in medians))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except RuntimeError as e:
        sys.exit(f"seed_sweep: {e}")
