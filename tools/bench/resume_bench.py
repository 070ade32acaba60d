#!/usr/bin/env python3
"""Benchmark of `arcmas resume`: Architecture A on mixed_4day, run whole,
then run again and SIGKILLed at about 90 % of the whole run's wall time,
then resumed. Prints the wall times, how far the killed run had got (the
last whole trajectory row) and whether the resumed run equals the whole
one byte for byte. The kill is placed by progress: when the killed run's
trajectory.csv has reached 90 % of the whole run's size.

  tools/bench/resume_bench.py [ARCMAS] [--repeat N]
"""
import argparse
import filecmp
import os
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("arcmas", nargs="?", default=os.path.join(ROOT, "build", "release", "bin", "arcmas"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--at", type=float, default=0.9, help="kill when the trajectory has this fraction of its rows")
    a = ap.parse_args()
    scen = os.path.join(ROOT, "scenarios/cowbarn")
    args = [os.path.join(scen, "mixed_4day.yaml"), os.path.join(scen, "arc.yaml"), "-q"]
    work = tempfile.mkdtemp(prefix="arcmas-resume-bench-")
    try:
        whole = []
        for i in range(a.repeat):
            out = os.path.join(work, f"whole{i}")
            t0, c0 = time.perf_counter(), child_cpu()
            subprocess.run([a.arcmas, "run", *args[:2], "--out", out, "-q"], check=True, stdout=subprocess.DEVNULL)
            whole.append((time.perf_counter() - t0, child_cpu() - c0))
        t_whole = min(w for w, _ in whole)
        c_whole = min(c for _, c in whole)
        ref = os.path.join(work, "whole0")
        ref_rows = sum(1 for _ in open(os.path.join(ref, "trajectory.csv"), "rb")) - 1
        print(f"whole run (mixed_4day, arc): {t_whole:.3f} s wall, {c_whole:.3f} s CPU (best of {a.repeat}), {ref_rows} rows")
        for i in range(a.repeat):
            out = os.path.join(work, f"killed{i}")
            p = subprocess.Popen([a.arcmas, "run", *args[:2], "--out", out, "-q"], stdout=subprocess.DEVNULL)
            traj = os.path.join(out, "trajectory.csv")
            target = a.at * os.path.getsize(os.path.join(ref, "trajectory.csv"))
            while p.poll() is None and (not os.path.exists(traj) or os.path.getsize(traj) < target):
                time.sleep(0.001)
            p.send_signal(signal.SIGKILL)
            p.wait()
            with open(os.path.join(out, "trajectory.csv"), "rb") as f:
                rows = f.read().count(b"\n") - 1
            c_killed = child_cpu()
            t0 = time.perf_counter()
            r = subprocess.run([a.arcmas, "resume", out, "-q"], stdout=subprocess.DEVNULL)
            t_resume = time.perf_counter() - t0
            c_resume = child_cpu() - c_killed
            same = r.returncode == 0 and all(
                filecmp.cmp(os.path.join(ref, f), os.path.join(out, f), shallow=False)
                for f in ("trajectory.csv", "orchestrator.jsonl", "metrics.json"))
            print(f"killed at {100 * rows / ref_rows:5.1f} % of the rows; resume {t_resume:.3f} s wall "
                  f"= {100 * t_resume / t_whole:.0f} % of the whole run's, {c_resume:.3f} s CPU "
                  f"= {100 * c_resume / c_whole:.0f} %; byte-identical: {'yes' if same else 'NO'}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
