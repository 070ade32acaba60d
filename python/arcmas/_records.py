"""A run directory read into memory: the Run object."""

import json
import mmap
import os
from collections.abc import Mapping

import numpy as np

from . import _arcmas

# The logs a run directory may hold, by their name in the directory.
_ORCHESTRATOR = "orchestrator.jsonl"
_SUPERVISOR = "supervisor.jsonl"
_CASSETTE = "llm/calls.jsonl"
_TRAJECTORY = "trajectory.csv"


def _parse_jsonl(data):
    text = bytes(data).decode("utf-8", errors="replace")
    return [json.loads(line) for line in text.splitlines() if line.strip()]


def columns_of(text):
    """The columns of a CSV text (str or bytes-like) as arcmas writes it: a
    list of (name, values), the values a float64 array where every field is
    a number (an empty field NaN), else a list of str."""
    return _arcmas.parse_csv(text.encode() if isinstance(text, str) else text)


def _whole_lines(path):
    """A plain output file as far as its last whole line, mapped, not copied:
    the mapping outlives the file, so a run's private folder can be removed
    while its Run still reads it. (bytes-like, ends at a whole line)."""
    with open(path, "rb") as f:
        size = os.fstat(f.fileno()).st_size
        if size == 0:
            return b"", True
        mapped = mmap.mmap(f.fileno(), size, access=mmap.ACCESS_READ)
    whole = mapped.rfind(b"\n") + 1
    return memoryview(mapped)[:whole], whole == size


def records_of(columns):
    """The rows of columns_of() as a list of dicts."""
    names = [n for n, _ in columns]
    values = [v.tolist() if isinstance(v, np.ndarray) else v for _, v in columns]
    return [dict(zip(names, row)) for row in zip(*values)]


def table_of(columns):
    """A pandas DataFrame of columns_of(), or its rows as dicts without pandas."""
    try:
        import pandas as pd
    except ImportError:
        return records_of(columns)
    return pd.DataFrame({n: v for n, v in columns}, columns=[n for n, _ in columns])


class Trajectory(np.ndarray):
    """trajectory.csv as a numpy structured array: one field per column
    (float64 for numbers, str for the winners' names), one element per row."""

    def __array_finalize__(self, obj):
        pass

    def to_pandas(self):
        """The same table as a pandas DataFrame (pandas must be installed)."""
        import pandas as pd

        return pd.DataFrame({n: np.asarray(self[n]) for n in self.dtype.names}, columns=list(self.dtype.names))


def _trajectory_of(columns):
    dtype, data = [], []
    for name, values in columns:
        if isinstance(values, np.ndarray):
            dtype.append((name, np.float64))
            data.append(values)
        else:
            text = np.array(values, dtype=str) if values else np.array([], dtype="U1")
            dtype.append((name, text.dtype))
            data.append(text)
    rows = len(data[0]) if data else 0
    out = np.empty(rows, dtype=np.dtype(dtype))
    for (name, _), values in zip(dtype, data):
        out[name] = values
    return out.view(Trajectory)


class _Logs(Mapping):
    """agents[name]: one agent's log as a list of dicts, parsed when first read."""

    def __init__(self, texts):
        self._texts = texts
        self._parsed = {}

    def __getitem__(self, name):
        if name not in self._parsed:
            self._parsed[name] = _parse_jsonl(self._texts[name])
        return self._parsed[name]

    def __iter__(self):
        return iter(sorted(self._texts))

    def __len__(self):
        return len(self._texts)

    def __repr__(self):
        return "agents(" + ", ".join(self) + ")"


class Run:
    """One run: its manifest, metrics, trajectory and logs.

    ``status`` is the manifest's ("complete", "failed", "interrupted", or
    "running" for a run that was killed); ``metrics`` is None unless the run
    completed. ``trajectory``, ``agents[name]``, ``orchestrator``,
    ``supervisor`` and ``llm_calls`` are read as far as their files' last
    whole line; ``stops_short`` names the files that end before their
    writer ended them (a killed run's), with why. ``dir`` is the run
    directory, or None when the run was made with out=None and nothing of
    it was kept on disk."""

    def __init__(self, dir, manifest, metrics, texts, short):
        self.dir = dir
        self.manifest = manifest
        self.metrics = metrics
        self.stops_short = short
        self._texts = texts
        self._trajectory = None
        self.agents = _Logs({name[len("agents/"):-len(".jsonl")]: text for name, text in texts.items()
                             if name.startswith("agents/")})

    @property
    def status(self):
        return self.manifest.get("status")

    @property
    def trajectory(self):
        if self._trajectory is None:
            text = self._texts.get(_TRAJECTORY)
            self._trajectory = _trajectory_of(columns_of(text) if text else [])
        return self._trajectory

    def _log(self, name):
        key = "_parsed_" + name
        if key not in self.__dict__:
            text = self._texts.get(name)
            self.__dict__[key] = _parse_jsonl(text) if text is not None else []
        return self.__dict__[key]

    @property
    def orchestrator(self):
        return self._log(_ORCHESTRATOR)

    @property
    def supervisor(self):
        return self._log(_SUPERVISOR)

    @property
    def llm_calls(self):
        return self._log(_CASSETTE)

    def file_text(self, name):
        """The text of output @p name ("trajectory.csv", "agents/tc_5.jsonl",
        ...) as far as its last whole line, decompressed; None if absent."""
        data = self._texts.get(name)
        return None if data is None else bytes(data).decode("utf-8", errors="replace")

    def __repr__(self):
        m = self.manifest
        return "<arcmas.Run {} {} seed {}: {}{}>".format(
            m.get("scenario"), m.get("architecture"), m.get("seed"), self.status,
            "" if self.dir is None else ", " + str(self.dir))


def _output_names(run_dir):
    """The output files of @p run_dir by their plain names (without .gz/.zst)."""
    names = set()
    for root, _, files in os.walk(run_dir):
        for f in files:
            rel = os.path.relpath(os.path.join(root, f), run_dir)
            if rel in ("manifest.json", "metrics.json") or rel.endswith(".tmp") or rel.endswith(".stderr"):
                continue
            for suffix in (".gz", ".zst"):
                if rel.endswith(suffix):
                    rel = rel[: -len(suffix)]
            if rel.endswith(".jsonl") or rel.endswith(".csv"):
                names.add(rel.replace(os.sep, "/"))
    return sorted(names)


def read_run(run_dir, keep_dir=True, metrics=None):
    """Every file of @p run_dir read into a Run (see arcmas.load)."""
    from ._errors import ConfigError

    run_dir = os.fspath(run_dir)
    manifest_file = os.path.join(run_dir, "manifest.json")
    if not os.path.isdir(run_dir):
        raise ConfigError("{}: no such directory".format(run_dir))
    if not os.path.isfile(manifest_file):
        raise ConfigError("{}: not a run directory (no manifest.json)".format(run_dir))
    with open(manifest_file, encoding="utf-8") as f:
        manifest = json.load(f)
    if metrics is None:
        metrics_file = os.path.join(run_dir, "metrics.json")
        if os.path.isfile(metrics_file):
            with open(metrics_file, encoding="utf-8") as f:
                metrics = json.load(f)
    texts, short = {}, {}
    for name in _output_names(run_dir):
        plain = os.path.join(run_dir, name)
        if os.path.isfile(plain):
            texts[name], ended = _whole_lines(plain)
            if ended:
                continue
        # Compressed, or plain with a torn last line: the engine's reader
        # decodes it and says how it stops short.
        out = _arcmas.read_output(run_dir, name)
        if out is None:
            continue
        texts[name] = out["text"]
        if out["short"]:
            short[name] = out["short"]
    return Run(os.path.abspath(run_dir) if keep_dir else None, manifest, metrics, texts, short)
