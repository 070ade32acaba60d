#!/usr/bin/env python3
"""Plot one or more arcmas run directories on shared axes.

    tools/plot_run.py RUN_DIR [RUN_DIR ...] [-o figure.png]

Draws CO2 (C), barn temperature (T), the fan and heater commands (u1, u2) and
the outdoor temperature (T_out) from each run's trajectory.csv, one colour
per run, labelled with the run's scenario and architecture from its
manifest. Columns a run lacks are skipped.
"""
import argparse
import csv
import json
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PANELS = [("C", "CO2 [ppm]", [1000, 3000]), ("T", "T [degC]", [0, 5, 20]),
          ("u1", "fan u1 [%]", []), ("u2", "heater u2 [%]", []), ("T_out", "T_out [degC]", [])]


def load(run_dir):
    path = pathlib.Path(run_dir)
    with open(path / "trajectory.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    label = path.name
    manifest = path / "manifest.json"
    if manifest.exists():
        m = json.loads(manifest.read_text())
        label = f"{m.get('scenario', '?')} / {m.get('architecture', '?')} (seed {m.get('seed', '?')})"
    return label, rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="run directories written by `arcmas run`")
    parser.add_argument("-o", "--output", default="runs.png", help="image file to write (default runs.png)")
    args = parser.parse_args()

    runs = [load(r) for r in args.runs]
    fig, axes = plt.subplots(len(PANELS), 1, figsize=(11, 2.2 * len(PANELS)), sharex=True)
    for label, rows in runs:
        t = [float(r["t"]) / 3600.0 for r in rows]
        for ax, (col, ylabel, _) in zip(axes, PANELS):
            if rows and col in rows[0]:
                ax.plot(t, [float(r[col]) for r in rows], linewidth=0.8, label=label)
    for ax, (_, ylabel, limits) in zip(axes, PANELS):
        ax.set_ylabel(ylabel)
        for y in limits:
            ax.axhline(y, color="grey", linewidth=0.5, linestyle="--")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("time [h]")
    fig.tight_layout()
    fig.savefig(args.output, dpi=110)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
