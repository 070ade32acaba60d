"""What the barn's fit tools share: the CLI, its runs and the bounded compass search.

fit_reconstruction.py fits a scenario's free parameters with single runs of
Architecture A; fit_rule_mas.py fits rule agents' parameters with an
`arcmas compare` over several seeds. Both run the real CLI with `--set`
overrides in a private working folder, read what it wrote, and remove it.
Standard library only.
"""
import csv
import json
import pathlib
import shutil
import subprocess
import sys

SCEN = pathlib.Path(__file__).resolve().parent.parent
ROOT = SCEN.parent.parent


def find_cli(tool):
    """The arcmas CLI of the build tree, else the one on PATH; @p tool names
    the caller in the message when there is neither."""
    for candidate in (ROOT / "build" / "release" / "bin" / "arcmas", shutil.which("arcmas")):
        if candidate and pathlib.Path(candidate).exists():
            return str(candidate)
    sys.exit(f"{tool}: cannot find the arcmas CLI (build it, or put it on PATH)")


def read_table(path):
    """`arcmas compare`'s table.csv: {metric: (median, min, max)} of its one row."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if len(rows) != 1:
        raise ValueError(f"{path}: expected one architecture, found {len(rows)}")
    row = rows[0]
    if row["completed"] != row["seeds"]:
        raise ValueError(f"{path}: {row['completed']} of {row['seeds']} runs completed: {row['failures']}")
    names = [k[: -len("_median")] for k in row if k.endswith("_median")]
    return {n: (float(row[n + "_median"]), float(row[n + "_min"]), float(row[n + "_max"])) for n in names}


class Cli:
    """The arcmas CLI run in @p workdir; a failed command ends the tool
    with the command line and the CLI's message."""

    def __init__(self, exe, workdir, tool):
        self.exe, self.workdir, self.tool = exe, pathlib.Path(workdir), tool

    def _call(self, args, sets, what):
        cmd = [self.exe, *map(str, args)]
        for s in sets:
            cmd += ["--set", s]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"{self.tool}: the {what} failed ({' '.join(cmd)}):\n{r.stderr}")

    def metrics(self, scenario, arch, sets, tag):
        """One run of @p arch on @p scenario: its metrics.json."""
        out = self.workdir / tag
        self._call(["run", scenario, arch, "--out", out, "-q", "--force"], sets, "run")
        m = json.loads((out / "metrics.json").read_text())
        shutil.rmtree(out, ignore_errors=True)
        return m

    def compare(self, scenario, arch, sets, tag, seeds, jobs):
        """`arcmas compare` of @p arch on @p scenario over @p seeds:
        {metric: (median, min, max)}."""
        out = self.workdir / tag
        self._call(["compare", scenario, arch, "--seeds", seeds, "--jobs", jobs, "--out", out, "-q", "--force"],
                   sets, "compare")
        t = read_table(out / "table.csv")
        shutil.rmtree(out, ignore_errors=True)
        return t


def compass(evaluate, x, best, step, min_step, more):
    """Bounded compass search on [0, 1]^n from @p x (of cost @p best): try
    +-step on each axis (clipped to the bounds), move to the best trial if it
    lowers the cost, else halve the step; stop below @p min_step or when
    more() is false. @p evaluate takes a list of points and returns their
    costs. Returns (x, best)."""
    while step >= min_step and more():
        trials = []
        for i in range(len(x)):
            for sgn in (+1, -1):
                y = list(x)
                y[i] = round(min(1.0, max(0.0, y[i] + sgn * step)), 6)
                if tuple(y) != x:
                    trials.append(tuple(y))
        costs = evaluate(trials)
        j = min(range(len(trials)), key=lambda k: costs[k])
        if costs[j] < best:
            x, best = trials[j], costs[j]
            print(f"move  cost {best:.4f} step {step}", flush=True)
        else:
            step /= 2
            print(f"step  {step}", flush=True)
    return x, best
