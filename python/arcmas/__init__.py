"""arcmas from Python: runs, run directories and campaigns as Python values.

    import arcmas
    r = arcmas.run("scenarios/cowbarn/case_iib.yaml", "scenarios/cowbarn/arc.yaml", seed=11)
    r.metrics["iae_C"], r.trajectory["T"], r.agents["tc_5"][0]
    arcmas.load("runs/case_iib-arc-11")          # a run directory the CLI wrote
    arcmas.compare("scenarios/cowbarn/case_iib.yaml", ["...arc.yaml", "...rule_mas.yaml"])

The engine runs in this process, from the same library as the `arcmas`
command; compare and sweep start that command's worker processes, found
beside this module's prefix (or in the build tree it was built in).
"""

import json
import os
import shutil
import tempfile

from . import _arcmas
from ._errors import ArcmasError, ConfigError, Interrupted, RunError
from ._records import Run, Trajectory, columns_of, read_run, records_of, table_of

__all__ = ["run", "load", "validate", "compare", "sweep", "collect", "frame", "home", "Run", "Trajectory",
           "Collection", "ArcmasError", "ConfigError", "RunError", "Interrupted"]

__version__ = _arcmas.version()


def home():
    """Where this module's arcmas is: its executable (for compare's and
    sweep's workers), plugin and schema folders, and whether it is installed."""
    return _arcmas.home()


def frame(records):
    """A log (a list of dicts, such as run.agents["tc_5"]) as a pandas
    DataFrame, nested keys flattened ("detail.u_rule")."""
    import pandas as pd

    return pd.json_normalize(records)


def _value_text(value):
    # A string goes in as `--set key=value` takes it (read as YAML: "6000" is
    # a number there too); anything else as JSON, which YAML reads the same.
    if isinstance(value, str):
        return value
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return json.dumps(value)


def _overrides(set, outputs):
    items = []
    for key, value in (set or {}).items():
        items.append("{}={}".format(key, _value_text(value)))
    if isinstance(outputs, str):
        items.append("outputs.level=" + outputs)
    elif outputs:
        for key, value in outputs.items():
            items.append("outputs.{}={}".format(key, _value_text(value)))
    return items


def _seed(seed):
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise TypeError("seed: expected an int, got {!r}".format(seed))
    if seed < 0 or seed > 2**63 - 1:
        raise ValueError("seed: {} is outside 0 to {}".format(seed, 2**63 - 1))
    return seed


class _Scratch:
    """The private folder a call writes into when it is given no out: removed afterwards."""

    def __init__(self, out, tag):
        self.tmp = None if out is not None else tempfile.mkdtemp(prefix="arcmas-" + tag + "-")
        self.path = os.fspath(out) if out is not None else os.path.join(self.tmp, tag)
        self.kept = out is not None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.tmp is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)


def _partial_run(path, kept):
    try:
        return read_run(path, keep_dir=kept)
    except (ArcmasError, OSError, ValueError, RuntimeError):
        return None


def run(scenario, architecture, set=None, seed=None, out=None, outputs=None, force=False):
    """Run @p scenario with @p architecture in this process and return the Run.

    set: {"key": value} overrides, as `arcmas run --set key=value` (e.g.
    {"duration": 6000, "agents.tc_5.params.Kc": 2}); seed as `--seed`;
    outputs: what the run writes, as the `outputs` key ("metrics", or
    {"compression": "zstd", ...}). out: the run directory to write and keep
    (force replaces one that exists); with out=None the run is written into
    a private temporary folder, read into the Run and removed, so nothing of
    it stays on disk.

    Raises ConfigError for bad input (the line `arcmas run` prints, before
    anything runs), RunError when the run fails, Interrupted (a RunError and
    a KeyboardInterrupt) when Ctrl-C stops it. The GIL is released while the
    engine runs."""
    overrides = _overrides(set, outputs)
    seed = _seed(seed)
    with _Scratch(out, "run") as where:
        r = _arcmas.run(os.fspath(scenario), os.fspath(architecture), overrides, seed, where.path,
                        bool(force))
        if r["status"] == "bad_input":
            raise ConfigError(r["error"])
        if r["status"] != "complete":
            partial = _partial_run(where.path, where.kept) if r["dir"] else None
            kind = Interrupted if partial is not None and partial.status == "interrupted" else RunError
            raise kind(r["error"], run=partial, dir=where.path if where.kept else None)
        return read_run(where.path, keep_dir=where.kept, metrics=json.loads(r["metrics"]))


def load(run_dir):
    """Read a run directory (plain or compressed, complete, failed, stopped
    or killed) into the same Run that `run` returns. A killed run's files
    are read up to their last whole line (see Run.stops_short)."""
    return read_run(run_dir)


def _check(problem):
    if problem:
        raise ConfigError(problem)


def validate(*files, set=None, seed=None):
    """Check files as `arcmas validate` does: a scenario and an architecture
    together get every check a run makes before its first sample; a
    campaign every check a sweep makes; any other file the checks that need
    only it. Returns None, or raises ConfigError for the first problem."""
    files = [os.fspath(f) for f in files]
    if not files:
        raise TypeError("validate: give at least one file")
    overrides = _overrides(set, None)
    seed = _seed(seed)
    keys = [frozenset(_arcmas.top_keys(f)) for f in files]
    pair = (len(files) == 2 and "scenario" in keys[0] and "architecture" not in keys[0]
            and "architecture" in keys[1] and "scenario" not in keys[1])
    if pair:
        _check(_arcmas.validate_run(files[0], files[1], overrides, seed))
        return None
    if (overrides or seed is not None) and not (len(files) == 1 and "scenarios" not in keys[0]):
        raise ConfigError("validate: set and seed apply to one run: give a scenario and an architecture, or one "
                          "scenario, architecture or run file (a campaign's overrides are in its YAML)")
    for f, k in zip(files, keys):
        if "scenarios" in k and "architectures" in k:
            _check(_arcmas.validate_campaign(f))
        else:
            _check(_arcmas.validate_file(f, overrides, seed))
    return None


def _read_table(path):
    with open(path, "rb") as f:
        return columns_of(f.read())


def _seeds_text(seeds):
    if seeds is None:
        return ""
    if isinstance(seeds, str):
        return seeds
    if isinstance(seeds, int):
        return str(seeds)
    return ",".join(str(_seed(s)) for s in seeds)


def compare(scenario, architectures, set=None, seeds=None, jobs=0, out=None, force=False, progress=False):
    """`arcmas compare`: every architecture on identical inputs, as worker
    runs of the arcmas command, then its table. Returns table.csv as a
    pandas DataFrame (its rows as dicts without pandas); with out, the
    directory (tables, figures, report.html, runs/) is kept there.

    seeds: None (the scenario's), a list of ints or "1-3,7" as --seeds."""
    if isinstance(architectures, (str, os.PathLike)):
        architectures = [architectures]
    overrides = _overrides(set, None)
    with _Scratch(out, "compare") as where:
        r = _arcmas.compare(os.fspath(scenario), [os.fspath(a) for a in architectures], overrides,
                            _seeds_text(seeds), int(jobs), where.path, bool(force), bool(progress))
        if r["status"] == "bad_input":
            raise ConfigError(r["error"])
        if r["status"] != "complete":
            kind = Interrupted if r["interrupted"] else RunError
            raise kind(r["error"], dir=where.path if where.kept else None)
        table = table_of(_read_table(os.path.join(where.path, "table.csv")))
        if hasattr(table, "attrs") and where.kept:
            table.attrs["dir"] = where.path
        return table


class Collection:
    """What `arcmas collect` makes of a sweep directory: ``runs`` (runs.csv,
    one row per planned run) and ``summary`` (summary.csv, one row per group
    and metric), each a pandas DataFrame or a list of dicts; ``dir`` the
    sweep directory (None when it was not kept)."""

    def __init__(self, dir, runs, summary, counts):
        self.dir = dir
        self.runs = runs
        self.summary = summary
        self.counts = counts

    def __repr__(self):
        return "<arcmas.Collection {} runs, {} complete, {} groups{}>".format(
            self.counts["runs"], self.counts["complete"], self.counts["groups"],
            "" if self.dir is None else ", " + str(self.dir))


def _collect(dir, by, kept):
    r = _arcmas.collect(dir, list(by or []))
    if r["error"]:
        raise ConfigError(r["error"])
    written = r["written"]
    runs = table_of(_read_table(written[0]))
    summary = table_of(_read_table(written[1]))
    counts = {k: r[k] for k in ("runs", "complete", "groups")}
    return Collection(os.path.abspath(dir) if kept else None, runs, summary, counts)


def collect(dir, by=None):
    """`arcmas collect DIR [--by ...]`: returns a Collection of its tables."""
    if isinstance(by, str):
        by = [by]
    return _collect(os.fspath(dir), by, True)


def sweep(campaign, jobs=0, out=None, shard=None, verify=False, progress=False):
    """`arcmas sweep CAMPAIGN --out DIR`, then `collect DIR`: every run of the
    campaign's plan not complete yet, as worker runs of the arcmas command.
    Returns the Collection; with out=None the sweep directory is a private
    temporary folder, removed afterwards. Raises ConfigError for bad input,
    RunError when some run failed (its ``dir`` the kept sweep directory)."""
    with _Scratch(out, "sweep") as where:
        r = _arcmas.sweep(os.fspath(campaign), where.path, int(jobs), shard or "", bool(verify), bool(progress))
        if r["status"] == "bad_input":
            raise ConfigError(r["error"])
        if r["status"] != "complete":
            kind = Interrupted if r["interrupted"] else RunError
            raise kind(r["error"], dir=where.path if where.kept else None)
        return _collect(where.path, None, where.kept)
