#!/usr/bin/env python3
"""arcmas.run from Python against the arcmas command, in one sitting.

    PYTHONPATH=build/release/python python3 tools/bench/python_overhead.py [--repeats N]
        [--scenario S] [--architecture A] [--arcmas BIN]

Runs the scenario (default the 4-day mixed one) with architecture A
(arc.yaml) N times (default 10) each way, interleaved so that both see the
same machine: `arcmas run ... --out DIR -q` as a process, arcmas.run(...,
out=DIR) in this process (into a directory, as the command writes one), and
arcmas.run(...) with out=None (a private temporary folder read into memory
and removed). Prints the medians and their ratios to the command's; the
target is at most 1.1. The Run's trajectory is not parsed: it is read when
first used, after the timed call.
"""

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import arcmas


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    source = os.path.dirname(os.path.dirname(here))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=10)
    ap.add_argument("--scenario", default=os.path.join(source, "scenarios/cowbarn", "mixed_4day.yaml"))
    ap.add_argument("--architecture", default=os.path.join(source, "scenarios/cowbarn", "arc.yaml"))
    ap.add_argument("--arcmas", default=arcmas.home()["executable"], help="the arcmas command (default: the module's)")
    a = ap.parse_args()
    if a.repeats < 1:
        ap.error("--repeats: at least 1")

    work = tempfile.mkdtemp(prefix="arcmas-pybench-")
    times = {"cli": [], "python out=DIR": [], "python out=None": []}
    try:
        def cli():
            d = os.path.join(work, "cli")
            subprocess.run([a.arcmas, "run", a.scenario, a.architecture, "--out", d, "--force", "-q"], check=True,
                           stdout=subprocess.DEVNULL)

        def in_dir():
            arcmas.run(a.scenario, a.architecture, out=os.path.join(work, "py"), force=True)

        def in_memory():
            arcmas.run(a.scenario, a.architecture)

        ways = [("cli", cli), ("python out=DIR", in_dir), ("python out=None", in_memory)]
        for f in (w for _, w in ways):  # warm the page cache and the plugins once
            f()
        for _ in range(a.repeats):
            for name, f in ways:
                t0 = time.perf_counter()
                f()
                times[name].append(time.perf_counter() - t0)
    finally:
        shutil.rmtree(work, ignore_errors=True)

    base = statistics.median(times["cli"])
    print("{} with {}, {} repeats each (interleaved), medians:".format(
        os.path.basename(a.scenario), os.path.basename(a.architecture), a.repeats))
    for name, ts in times.items():
        m = statistics.median(ts)
        print("  {:<16} {:8.3f} s  (min {:.3f}, max {:.3f})  ratio to the command {:.3f}".format(
            name, m, min(ts), max(ts), m / base))
    worst = max(statistics.median(times[n]) for n in times if n != "cli") / base
    print("arcmas.run / arcmas run: {:.3f} (target at most 1.1): {}".format(worst, "ok" if worst <= 1.1 else "over"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
