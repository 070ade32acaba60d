#!/usr/bin/env python3
"""Deprecated: seed sweeps are campaigns now (`arcmas sweep`, `arcmas collect`).

    tools/seed_sweep.py SCENARIO.yaml ARCHITECTURE.yaml --seeds 1-8 [--out DIR] [--jobs N] [-- EXTRA ARGS]

prints a deprecation line and runs the equivalent `arcmas compare` (the
same runner, one architecture, those seeds; its table.md gives the median
and range of every reported metric). For a campaign, see the README's
"Campaigns" section.
"""
import argparse
import os
import pathlib
import shutil
import sys


def find_cli():
    here = pathlib.Path(__file__).resolve().parent.parent
    for candidate in (here / "build" / "release" / "bin" / "arcmas", shutil.which("arcmas")):
        if candidate and pathlib.Path(candidate).exists():
            return str(candidate)
    sys.exit("seed_sweep: cannot find the arcmas CLI (build it, or put it on PATH)")


def main():
    p = argparse.ArgumentParser(description="Deprecated wrapper around `arcmas compare`.")
    p.add_argument("scenario")
    p.add_argument("architecture")
    p.add_argument("--seeds", required=True)
    p.add_argument("--out")
    p.add_argument("--jobs", type=int)
    p.add_argument("--metrics", help="ignored: the columns are the scenario's report: key")
    # What follows "--" goes to compare as it is, and so does an option this
    # script does not know; its own options may come before or after the files.
    argv = sys.argv[1:]
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    a, unknown = p.parse_known_args(argv[:argv.index("--")] if "--" in argv else argv)
    extra = unknown + extra
    print("seed_sweep.py is deprecated: use a campaign (`arcmas sweep CAMPAIGN.yaml --out DIR`, then "
          "`arcmas collect DIR`) or `arcmas compare`; running `arcmas compare` now", file=sys.stderr)
    cmd = [find_cli(), "compare", a.scenario, a.architecture, "--seeds", a.seeds]
    if a.out:
        cmd += ["--out", a.out, "--force"]
    if a.jobs:
        cmd += ["--jobs", str(a.jobs)]
    cmd += extra
    os.execv(cmd[0], cmd)


if __name__ == "__main__":
    main()
