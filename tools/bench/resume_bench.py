#!/usr/bin/env python3
"""Benchmark of `arcmas resume`: Architecture A on mixed_4day, run whole,
then run again and SIGKILLed at about 90 % of the whole run's wall time,
then resumed. Prints the wall times, how far the killed run had got (the
last whole trajectory row) and whether the resumed run equals the whole
one byte for byte (for compressed outputs: whether the decoded files are;
the compressed bytes depend on when each flush fell). The kill is placed
by progress: when the killed run's trajectory file has reached 90 % of the
whole run's size.

  tools/bench/resume_bench.py [ARCMAS] [--repeat N] [--compression none|gzip|zstd]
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
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


SUFFIX = {"none": "", "gzip": ".gz", "zstd": ".zst"}


def read_text(path):
    """A run file's text, decoded by its suffix; a killed run's file decodes
    as far as it goes (the caller counts whole lines only)."""
    if path.endswith(".gz"):
        data, out = open(path, "rb").read(), []
        while data:
            d = zlib.decompressobj(16 + zlib.MAX_WBITS)
            try:
                out.append(d.decompress(data))
            except zlib.error:
                break
            if not d.eof:
                break
            data = d.unused_data
        return b"".join(out)
    if path.endswith(".zst"):  # the zstd command: no Python module needed
        return subprocess.run(["zstd", "-dcq", path], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL).stdout
    return open(path, "rb").read()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("arcmas", nargs="?", default=os.path.join(ROOT, "build", "release", "bin", "arcmas"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--at", type=float, default=0.9, help="kill when the trajectory has this fraction of its rows")
    ap.add_argument("--compression", choices=sorted(SUFFIX), default="none", help="outputs.compression of every run")
    a = ap.parse_args()
    scen = os.path.join(ROOT, "scenarios/cowbarn")
    args = [os.path.join(scen, "mixed_4day.yaml"), os.path.join(scen, "arc.yaml"), "-q",
            "--set", f"outputs.compression={a.compression}"]
    sfx = SUFFIX[a.compression]
    trajectory = "trajectory.csv" + sfx
    work = tempfile.mkdtemp(prefix="arcmas-resume-bench-")
    try:
        whole = []
        for i in range(a.repeat):
            out = os.path.join(work, f"whole{i}")
            t0, c0 = time.perf_counter(), child_cpu()
            subprocess.run([a.arcmas, "run", *args[:2], "--out", out, *args[2:]], check=True, stdout=subprocess.DEVNULL)
            whole.append((time.perf_counter() - t0, child_cpu() - c0))
        t_whole = min(w for w, _ in whole)
        c_whole = min(c for _, c in whole)
        ref = os.path.join(work, "whole0")
        ref_rows = read_text(os.path.join(ref, trajectory)).count(b"\n") - 1
        print(f"whole run (mixed_4day, arc, compression {a.compression}): {t_whole:.3f} s wall, "
              f"{c_whole:.3f} s CPU (best of {a.repeat}), {ref_rows} rows")
        for i in range(a.repeat):
            out = os.path.join(work, f"killed{i}")
            p = subprocess.Popen([a.arcmas, "run", *args[:2], "--out", out, *args[2:]], stdout=subprocess.DEVNULL)
            traj = os.path.join(out, trajectory)
            target = a.at * os.path.getsize(os.path.join(ref, trajectory))
            while p.poll() is None and (not os.path.exists(traj) or os.path.getsize(traj) < target):
                time.sleep(0.001)
            p.send_signal(signal.SIGKILL)
            p.wait()
            rows = read_text(traj).count(b"\n") - 1
            c_killed = child_cpu()
            t0 = time.perf_counter()
            r = subprocess.run([a.arcmas, "resume", out, "-q"], stdout=subprocess.DEVNULL)
            t_resume = time.perf_counter() - t0
            c_resume = child_cpu() - c_killed
            same = r.returncode == 0 and filecmp.cmp(os.path.join(ref, "metrics.json"),
                                                     os.path.join(out, "metrics.json"), shallow=False) and all(
                read_text(os.path.join(ref, f + sfx)) == read_text(os.path.join(out, f + sfx))
                for f in ("trajectory.csv", "orchestrator.jsonl"))
            print(f"killed at {100 * rows / ref_rows:5.1f} % of the rows; resume {t_resume:.3f} s wall "
                  f"= {100 * t_resume / t_whole:.0f} % of the whole run's, {c_resume:.3f} s CPU "
                  f"= {100 * c_resume / c_whole:.0f} %; {'byte-identical' if not sfx else 'decoded byte-identical'}: {'yes' if same else 'NO'}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
