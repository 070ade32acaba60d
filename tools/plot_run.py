#!/usr/bin/env python3
"""Deprecated: use `arcmas plot RUN_DIR... -o DIR`, which this calls.

    tools/plot_run.py RUN_DIR [RUN_DIR ...] [-o DIR]
"""
import os
import pathlib
import shutil
import sys


def main(argv):
    print("tools/plot_run.py is deprecated; running `arcmas plot` instead", file=sys.stderr)
    built = pathlib.Path(__file__).resolve().parent.parent / "build" / "release" / "bin" / "arcmas"
    arcmas = os.environ.get("ARCMAS") or (str(built) if built.exists() else shutil.which("arcmas"))
    if not arcmas:
        print("error: no arcmas executable: build it, put it on PATH or set ARCMAS", file=sys.stderr)
        return 1
    try:
        os.execv(arcmas, [arcmas, "plot", *argv])
    except OSError as e:
        how = " (ARCMAS)" if os.environ.get("ARCMAS") else ""
        print(f"error: cannot run {arcmas}{how}: {e.strerror}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
