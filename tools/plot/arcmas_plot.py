#!/usr/bin/env python3
"""Figures of arcmas run directories (what `arcmas plot` runs).

    arcmas_plot.py RUN_DIR... -o DIR [--label NAME]... [--signals A,B,...]
                   [--format png|svg|pdf] [--from SECONDS] [--to SECONDS]

Writes figure files (PNG unless --format says otherwise) and DIR/figures.json:
  overlay.png           the panels of the scenario's `figures: overlay`, one
                        line per run in each panel, with the declared
                        reference lines and shaded bands; with --signals one
                        panel per signal named instead; for a scenario that
                        declares no overlay, a default set by the signals'
                        roles (each state with the setpoints the agents hold
                        it to, the inputs, the disturbances that move);
  modes_<run>.png       for each run with agents/*.jsonl: one row per agent,
                        coloured by the mode it reported (a record holds
                        until the next one);
  winners.png           for each MV with a <mv>_winner column: one row per
                        run, coloured by the element whose request won;
  supervisor_<run>.png  for each run with supervisor.jsonl: the regime it
                        named and each parameter it set, over time.

Nothing here knows a plant: panels, signals, units and bands come from the
scenario's `figures:` section, taken from the first run's manifest, or from
the roles its config gives the signals (states, actuators, disturbances,
schedules, the agents' cv and sp).

Exit codes: 0 written, 1 matplotlib missing or a figure failed, 2 bad input.
The output is deterministic: fixed size and resolution, no dates in the PNG
metadata, colours assigned in sorted order of names.
"""
import argparse
import csv
import io
import json
import pathlib
import re
import sys

DPI = 100
WIDTH_IN = 11.0
# Colours by position, from the Okabe-Ito palette (told apart with the common
# colour-vision deficiencies); names (elements, regimes) take them in sorted
# order. Black is left out (the reference lines are dark grey).
PALETTE = ["#0072B2", "#E69F00", "#009E73", "#D55E00", "#56B4E9", "#CC79A7", "#F0E442", "#000000"]
NONE_COLOUR = "#dddddd"  # a record without a mode, a sample without a winner
# The operator modes read as what they mean: idle neutral, active the
# palette's blue, saturated its vermillion (a warning); any other mode
# name takes the palette's remaining colours in sorted order.
MODE_COLOURS = {"IDLE": "#bbbbbb", "ACTIVE": "#0072B2", "SATURATED": "#D55E00"}
FORMATS = ("png", "svg", "pdf")


class BadInput(Exception):
    """A run directory that cannot be read; the message names it."""


def output_file(path, name):
    """The file holding output `name` of a run directory: plain, gzip
    (.gz) or zstd (.zst); None if there is none."""
    for suffix in ("", ".gz", ".zst"):
        candidate = path / (name + suffix)
        if candidate.is_file():
            return candidate
    return None


def open_text(path, newline=None):
    """A run output opened as text, decompressed by its suffix, holding its
    whole lines only, as every arcmas reader keeps them: a killed run's
    file, whose compressed stream stops short or whose last line is torn,
    reads as the lines before that. Bytes that do not decode (a changed
    byte, a checksum that disagrees) are bad input."""
    data = path.read_bytes()
    if path.suffix in (".gz", ".zst"):
        data = decompressed(path, data)
    return io.StringIO(data[:data.rfind(b"\n") + 1].decode("utf-8"), newline=newline)


def decompressed(path, data):
    """What the gzip members or zstd frames of `data` hold, the last one
    perhaps cut short."""
    if path.suffix == ".gz":
        import zlib
        start, error, codec = (lambda: zlib.decompressobj(wbits=47)), zlib.error, "gzip"
    else:
        try:
            import zstandard
        except ImportError:
            raise BadInput(f"{path}: reading zstd needs the Python module zstandard "
                           "(Debian: python3-zstandard)") from None
        start, error, codec = zstandard.ZstdDecompressor().decompressobj, zstandard.ZstdError, "zstd"
    parts = []
    while data:
        stream = start()
        try:
            parts.append(stream.decompress(data))
        except error as e:
            raise BadInput(f"{path}: damaged {codec} data ({e}): a killed run leaves its files cut short, "
                           "never with changed bytes") from None
        if not stream.eof:
            break  # cut short: what a killed run leaves
        data = stream.unused_data
    return b"".join(parts)


def reading(path, read):
    """read()'s result; a file that cannot be decoded (not UTF-8, a corrupt
    gzip or zstd stream) is bad input named by its path."""
    try:
        return read()
    except BadInput:
        raise
    except (OSError, EOFError, UnicodeDecodeError, csv.Error) as e:
        raise BadInput(f"{path}: cannot be read: {e}") from None
    except Exception as e:  # zstandard's ZstdError derives from Exception alone
        if type(e).__name__ != "ZstdError":
            raise
        raise BadInput(f"{path}: cannot be read: {e}") from None


# The engine's bound on JSON nesting (arcmas/toolkit/bounded_json.hpp). Python's
# json module recurses once per level and raises RecursionError some way
# past it; a text deeper than this is refused before it is parsed.
MAX_JSON_DEPTH = 512
JSON_MARKS = re.compile(r'[\[\]{}"\\]')


def too_deep_at(text):
    """The offset of the bracket that opens level MAX_JSON_DEPTH + 1 of
    `text` (brackets in strings aside), or None."""
    if text.count("[") + text.count("{") <= MAX_JSON_DEPTH:
        return None
    depth, in_string, escaped = 0, False, -1
    for m in JSON_MARKS.finditer(text):
        i, c = m.start(), m.group()
        if i == escaped:
            continue
        if c == "\\":
            escaped = i + 1
        elif c == '"':
            in_string = not in_string
        elif in_string:
            continue
        elif c in "[{":
            depth += 1
            if depth > MAX_JSON_DEPTH:
                return i
        elif depth:
            depth -= 1
    return None


def json_value(text, where):
    """`text` parsed as JSON, refused as bad input past MAX_JSON_DEPTH;
    where(offset) names the place of a byte ("file:line:col")."""
    at = too_deep_at(text)
    try:
        if at is None:
            return json.loads(text)
    except RecursionError:
        at = None
    raise BadInput(f"{where(at)}: not JSON: nested deeper than {MAX_JSON_DEPTH} levels; "
                   "expected a flatter JSON text")


def read_jsonl(path):
    """The records of a log, each an object whose "t", if any, is a number."""
    def read():
        records = []
        with open_text(path) as f:
            for number, line in enumerate(f, 1):
                if line.strip():
                    try:
                        record = json_value(line, lambda at: f"{path}:{number}:{1 + (at or 0)}")
                    except json.JSONDecodeError as e:
                        raise BadInput(f"{path}:{number}:{e.colno}: not a JSON line: {e.msg}") from None
                    if not isinstance(record, dict):
                        raise BadInput(f"{path}:{number}: expected a JSON object, got {type(record).__name__}")
                    t = record.get("t")
                    if t is not None and (isinstance(t, bool) or not isinstance(t, (int, float))):
                        raise BadInput(f"{path}:{number}: t: expected a number, got {json.dumps(t)}")
                    mode = record.get("mode")
                    if mode is not None and not isinstance(mode, str):
                        raise BadInput(f"{path}:{number}: mode: expected a string, got {json.dumps(mode)}")
                    records.append(record)
        return records
    return reading(path, read)


def line_col(text, offset):
    """ "line:col" (both from 1) of character `offset` of `text`."""
    line = text.count("\n", 0, offset) + 1
    column = offset - (text.rfind("\n", 0, offset) + 1) + 1
    return f"{line}:{column}"


def read_run(path):
    """Everything the figures read from one run directory, in one place (a
    compressed run directory is to be read here and nowhere else)."""
    path = pathlib.Path(path)
    if not path.is_dir():
        raise BadInput(f"{path}: not a directory")
    manifest_path = path / "manifest.json"
    if not manifest_path.is_file():
        raise BadInput(f"{path}: not a run directory (no manifest.json)")
    try:
        text = reading(manifest_path, lambda: manifest_path.read_text(encoding="utf-8"))
        manifest = json_value(text, lambda at: f"{manifest_path}:{line_col(text, at or 0)}")
    except json.JSONDecodeError as e:
        raise BadInput(f"{manifest_path}:{e.lineno}:{e.colno}: not JSON: {e.msg}") from None
    if not isinstance(manifest, dict) or not isinstance(manifest.get("config"), dict):
        raise BadInput(f"{manifest_path}: not a run manifest (no 'config' object)")
    trajectory_path = output_file(path, "trajectory.csv")
    if trajectory_path is None:
        raise BadInput(f"{path}: run directory without trajectory.csv")
    def read_trajectory():
        with open_text(trajectory_path, newline="") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            if not header or header[0] != "t":
                raise BadInput(f"{trajectory_path}:1:1: not a trajectory (the first column is not 't')")
            return header, list(reader)
    header, rows = reading(trajectory_path, read_trajectory)
    for number, row in enumerate(rows, 2):
        try:
            float(row[0])
        except (IndexError, ValueError):
            raise BadInput(f"{trajectory_path}:{number}:1: t: expected a number, got "
                           f"{json.dumps(row[0] if row else '')}") from None
    columns = {name: [row[i] if i < len(row) else "" for row in rows] for i, name in enumerate(header)}
    agents = {}
    agent_dir = path / "agents"
    if agent_dir.is_dir():
        for file in sorted(agent_dir.glob("*.jsonl*")):
            name = file.name.split(".jsonl")[0]
            if file.name in (name + ".jsonl", name + ".jsonl.gz", name + ".jsonl.zst"):
                agents[name] = read_jsonl(file)
    supervisor_path = output_file(path, "supervisor.jsonl")
    supervisor = read_jsonl(supervisor_path) if supervisor_path is not None else None
    return {"dir": path, "manifest": manifest, "header": header, "columns": columns,
            "agents": agents, "supervisor": supervisor}


def numbers(run, name):
    """A numeric column as floats, or None when the run lacks it."""
    column = run["columns"].get(name)
    if column is None:
        return None
    try:
        return [float(x) for x in column]
    except ValueError:
        return None


def hours(run):
    return [float(t) / 3600.0 for t in run["columns"]["t"]]


def uses_stand_in(manifest):
    return any(p.get("plugin") == "emulated" and str(p.get("role", "")).startswith("llm:")
               for p in manifest.get("plugins", []))


def run_labels(runs, given):
    if given:
        labels = list(given)
    else:
        labels = [str(r["manifest"].get("architecture") or r["dir"].name) for r in runs]
        if len(set(labels)) < len(labels):
            labels = [f"{label} seed {r['manifest'].get('seed', '?')}" for label, r in zip(labels, runs)]
    seen = {}
    unique = []
    for label in labels:
        seen[label] = seen.get(label, 0) + 1
        unique.append(label if seen[label] == 1 else f"{label} ({seen[label]})")
    return unique


def file_part(label):
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", label).strip("_") or "run"


def sorted_colours(names):
    return {name: PALETTE[i % len(PALETTE)] for i, name in enumerate(sorted(names))}


def mode_colours(names):
    """The modes' colours: the fixed ones first, the others as sorted_colours."""
    rest = [n for n in sorted(names) if n not in MODE_COLOURS]
    spare = [c for c in PALETTE if c not in MODE_COLOURS.values()]
    out = {n: MODE_COLOURS[n] for n in sorted(names) if n in MODE_COLOURS}
    out.update({n: spare[i % len(spare)] for i, n in enumerate(rest)})
    return out


def segments(times, values, end):
    """[(start, width, value)] of a piecewise-constant signal: each value
    holds from its time until the next one (the last until @p end)."""
    out = []
    for i, (t, v) in enumerate(zip(times, values)):
        t_next = times[i + 1] if i + 1 < len(times) else end
        if out and out[-1][2] == v:
            start, _, _ = out[-1]
            out[-1] = (start, t_next - start, v)
        elif t_next > t:
            out.append((t, t_next - t, v))
    return out


class Figures:
    def __init__(self, plt, out_dir, runs, labels, fmt="png", window=(None, None)):
        self.plt = plt
        self.out = out_dir
        self.runs = runs
        self.labels = labels
        self.fmt = fmt
        self.window = window  # (from, to) in hours, None for the run's start or end
        self.written = []
        self.missing = []
        stand_ins = [label for label, run in zip(labels, runs) if uses_stand_in(run["manifest"])]
        self.note = ("emulated LLM stand-in (deterministic rules, not a language model) in: " +
                     ", ".join(stand_ins)) if stand_ins else ""
        self.end_h = max((hours(r)[-1] for r in runs if r["columns"]["t"]), default=0.0)
        self.start_h = 0.0
        if window[0] is not None:
            self.start_h = window[0]
        if window[1] is not None:
            self.end_h = min(self.end_h, window[1])

    def legend_label(self, i):
        return self.labels[i] + (" [emulated]" if uses_stand_in(self.runs[i]["manifest"]) else "")

    def save(self, fig, name, kind, title, runs, panels, axes):
        """Write @p fig (@p name's extension replaced by the format's); each
        panel gets its axes' box in the figure's pixels at DPI ([left, top,
        right, bottom], from the top left corner)."""
        name = name[:-len(".png")] + "." + self.fmt
        for ax in axes:
            ax.set_xlim(self.start_h, self.end_h)
        if self.note:
            fig.text(0.01, 0.005, self.note, fontsize=7, ha="left", va="bottom", style="italic")
        fig.set_dpi(DPI)
        fig.canvas.draw()
        height = fig.canvas.get_width_height()[1]
        for panel, ax in zip(panels, axes):
            box = ax.get_window_extent()
            panel["box"] = [round(box.x0), round(height - box.y1), round(box.x1), round(height - box.y0)]
        # No dates and no tool versions in the file, so the bytes depend on the data alone.
        metadata = {"png": {"Software": None}, "svg": {"Date": None, "Creator": None},
                    "pdf": {"CreationDate": None, "ModDate": None, "Producer": None, "Creator": None}}[self.fmt]
        if self.fmt == "svg":
            self.plt.rcParams["svg.hashsalt"] = "arcmas"
        fig.savefig(self.out / name, dpi=DPI, format=self.fmt, metadata=metadata)
        self.plt.close(fig)
        self.written.append({"file": name, "kind": kind, "title": title, "runs": runs, "panels": panels})

    def overlay(self, spec):
        panels_spec = (spec or {}).get("overlay", {}).get("panels")
        if not panels_spec:
            self.missing.append("overlay: the scenario declares no figures: overlay: panels")
            return
        scenario = self.runs[0]["manifest"].get("scenario", "")
        title = spec["overlay"].get("title") or f"{scenario}: overlay"
        fig, axes = self.plt.subplots(len(panels_spec), 1, figsize=(WIDTH_IN, 2.3 * len(panels_spec) + 0.8),
                                      sharex=True, squeeze=False)
        axes = [a[0] for a in axes]
        panels = []
        styles = ["-", "--", ":", "-."]
        for ax, panel in zip(axes, panels_spec):
            series = []
            signals = panel["signals"]
            for i, run in enumerate(self.runs):
                t = hours(run)
                for k, signal in enumerate(signals):
                    y = numbers(run, signal)
                    if y is None:
                        self.missing.append(f"overlay: run {self.labels[i]} has no column '{signal}'")
                        continue
                    label = self.legend_label(i) + (f": {signal}" if len(signals) > 1 else "")
                    ax.plot(t, y, color=PALETTE[i % len(PALETTE)], linestyle=styles[k % len(styles)],
                            linewidth=0.9, label=label)
                    series.append({"label": label, "points": len(y)})
            for line in panel.get("lines", []):
                label = line.get("label")
                if "value" in line:
                    ax.axhline(line["value"], color="#555555", linewidth=0.8, linestyle="--", label=label)
                else:
                    y = numbers(self.runs[0], line["signal"])
                    if y is None:
                        self.missing.append(f"overlay: reference line '{line['signal']}' is no column of "
                                            f"run {self.labels[0]}")
                        continue
                    ax.step(hours(self.runs[0]), y, where="post", color="#555555", linewidth=0.8,
                            linestyle="--", label=label or line["signal"])
            self.shade(ax, panel.get("regions", []))
            ax.set_title(panel["title"], fontsize=9, loc="left")
            if panel.get("ylabel"):
                ax.set_ylabel(panel["ylabel"], fontsize=8)
            ax.grid(alpha=0.3)
            # Beside the plot area, never over the data; long legends in columns.
            entries = len(ax.get_legend_handles_labels()[0])
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.005, 1.0), borderaxespad=0.0,
                      ncol=max(1, (entries + 11) // 12), frameon=False)
            panels.append({"title": panel["title"], "series": series})
        axes[-1].set_xlabel("time [h]")
        fig.suptitle(title, fontsize=10)
        fig.tight_layout(rect=(0, 0.02, 1, 1))
        self.save(fig, "overlay.png", "overlay", title, list(self.labels), panels, axes)

    @staticmethod
    def shade(ax, regions):
        if not regions:
            return
        low, high = ax.get_ylim()
        # Keep every band's edge in view, so a band the data never reaches still shows.
        for region in regions:
            for edge in (region.get("above"), region.get("below")):
                if edge is not None:
                    low, high = min(low, edge), max(high, edge)
        margin = 0.08 * (high - low or 1.0)
        low, high = low - margin, high + margin
        for region in regions:
            ax.axhspan(region.get("above", low), region.get("below", high), color="#d62728", alpha=0.15,
                       linewidth=0, label=region.get("label"))
        ax.set_ylim(low, high)

    def raster(self, ax, rows, colours):
        """rows: [(row label, times [h], values)]; draws one bar row each."""
        series = []
        for r, (label, times, values) in enumerate(rows):
            for start, width, value in segments(times, values, self.end_h):
                ax.broken_barh([(start, width)], (r - 0.4, 0.8), facecolors=colours.get(value, NONE_COLOUR),
                               linewidth=0)
            series.append({"label": label, "points": len(values)})
        ax.set_yticks(range(len(rows)))
        ax.set_yticklabels([row[0] for row in rows], fontsize=8)
        ax.set_ylim(len(rows) - 0.5, -0.5)
        shown = [name for name in colours if any(name in values for _, _, values in rows)]
        handles = [self.plt.Rectangle((0, 0), 1, 1, color=colours[name]) for name in shown]
        ax.legend(handles, shown, fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
        return series

    def modes(self):
        for i, run in enumerate(self.runs):
            if not run["agents"]:
                self.missing.append(f"modes: run {self.labels[i]} has no agents/*.jsonl")
                continue
            order = [a.get("name") for a in run["manifest"]["config"].get("agents", []) if isinstance(a, dict)]
            names = [n for n in order if n in run["agents"]] + sorted(n for n in run["agents"] if n not in order)
            rows = []
            for name in names:
                records = run["agents"][name]
                rows.append((name, [float(r.get("t", 0)) / 3600.0 for r in records],
                             [r.get("mode") or "(none)" for r in records]))
            colours = mode_colours({v for _, _, values in rows for v in values if v != "(none)"})
            if any("(none)" in values for _, _, values in rows):
                colours["(none)"] = NONE_COLOUR
            title = f"{self.legend_label(i)}: agent modes"
            fig, ax = self.plt.subplots(figsize=(WIDTH_IN, 0.45 * len(rows) + 1.6))
            series = self.raster(ax, rows, colours)
            ax.set_xlabel("time [h]")
            ax.set_title(title, fontsize=10)
            fig.tight_layout(rect=(0, 0.03, 1, 1))
            self.save(fig, f"modes_{file_part(self.labels[i])}.png", "modes", title, [self.labels[i]],
                      [{"title": "modes", "series": series}], [ax])

    def winners(self):
        mvs = [name[:-len("_winner")] for name in self.runs[0]["header"] if name.endswith("_winner")]
        if not mvs:
            self.missing.append("winners: no <mv>_winner column in the trajectory")
            return
        elements = {v for run in self.runs for mv in mvs for v in run["columns"].get(mv + "_winner", []) if v}
        colours = sorted_colours(elements)
        if any("" in run["columns"].get(mv + "_winner", []) for run in self.runs for mv in mvs):
            colours["(none)"] = NONE_COLOUR
        fig, axes = self.plt.subplots(len(mvs), 1, figsize=(WIDTH_IN, (0.45 * len(self.runs) + 1.0) * len(mvs) + 0.8),
                                      sharex=True, squeeze=False)
        panels = []
        for ax, mv in zip((a[0] for a in axes), mvs):
            rows = []
            for i, run in enumerate(self.runs):
                column = run["columns"].get(mv + "_winner")
                if column is None:
                    self.missing.append(f"winners: run {self.labels[i]} has no column '{mv}_winner'")
                    continue
                rows.append((self.legend_label(i), hours(run), [v or "(none)" for v in column]))
            series = self.raster(ax, rows, colours)
            ax.set_title(f"{mv}: winning element", fontsize=9, loc="left")
            panels.append({"title": mv, "series": series})
        axes[-1][0].set_xlabel("time [h]")
        title = "selector winners per MV"
        fig.suptitle(title, fontsize=10)
        fig.tight_layout(rect=(0, 0.02, 1, 1))
        self.save(fig, "winners.png", "winners", title, list(self.labels), panels, [a[0] for a in axes])

    def supervisor(self):
        for i, run in enumerate(self.runs):
            records = run["supervisor"]
            if records is None:
                self.missing.append(f"supervisor: run {self.labels[i]} has no supervisor.jsonl")
                continue
            times = [float(r.get("t", 0)) / 3600.0 for r in records]
            regimes = [str(r.get("regime") or "(none)") for r in records]
            parameters = sorted({k for r in records for k in (r.get("parameters") or {})})
            fig, axes = self.plt.subplots(1 + len(parameters), 1, sharex=True, squeeze=False,
                                          figsize=(WIDTH_IN, 1.4 + 1.6 * len(parameters) + 0.8))
            axes = [a[0] for a in axes]
            colours = sorted_colours({v for v in regimes if v != "(none)"})
            if "(none)" in regimes:
                colours["(none)"] = NONE_COLOUR
            series = self.raster(axes[0], [("regime", times, regimes)], colours)
            axes[0].set_title("regime", fontsize=9, loc="left")
            panels = [{"title": "regime", "series": series}]
            for ax, name in zip(axes[1:], parameters):
                points = [(t, float(r["parameters"][name])) for t, r in zip(times, records)
                          if isinstance(r.get("parameters"), dict) and name in r["parameters"]]
                xs = [p[0] for p in points] + ([self.end_h] if points else [])
                ys = [p[1] for p in points] + ([points[-1][1]] if points else [])
                ax.step(xs, ys, where="post", color=PALETTE[0], linewidth=1.0, label=name)
                ax.set_title(name, fontsize=9, loc="left")
                ax.grid(alpha=0.3)
                panels.append({"title": name, "series": [{"label": name, "points": len(points)}]})
            axes[-1].set_xlabel("time [h]")
            title = f"{self.legend_label(i)}: supervisor"
            fig.suptitle(title, fontsize=10)
            fig.tight_layout(rect=(0, 0.02, 1, 1))
            self.save(fig, f"supervisor_{file_part(self.labels[i])}.png", "supervisor", title,
                      [self.labels[i]], panels, axes)


def figure_spec(runs, labels):
    spec = runs[0]["manifest"]["config"].get("figures")
    for label, run in zip(labels[1:], runs[1:]):
        if run["manifest"]["config"].get("figures") != spec:
            print(f"warning: run {label} declares other figures than run {labels[0]}; "
                  f"drawing those of {labels[0]}", file=sys.stderr)
    if not (spec or {}).get("overlay", {}).get("panels"):
        spec = dict(spec or {})
        spec["overlay"] = default_overlay(runs[0])
    return spec


def varies(run, name):
    values = run["columns"].get(name) or []
    return any(v != values[0] for v in values[1:])


def default_overlay(run):
    """The overlay of a scenario that declares none, from its signals' roles:
    one panel per state, with the setpoints its agents hold it to (an agent's
    cv and sp); one with the actuators' inputs; one with the disturbances
    that move. Only columns the trajectory has."""
    config = run["manifest"]["config"]
    header = run["header"]
    states = [s for s in run["manifest"].get("initial_state") or {} if s in header]
    agents = [a for a in config.get("agents") or [] if isinstance(a, dict)]
    panels = []
    for state in states:
        signals = [state]
        for agent in agents:
            params = agent.get("params") or {}
            sp = params.get("sp")
            if params.get("cv") == state and isinstance(sp, str) and sp in header and sp not in signals:
                signals.append(sp)
        panels.append({"signals": signals, "title": f"{state} (state)", "ylabel": state})
    inputs = [m for m in config.get("actuators") or {} if m in header]
    if inputs:
        panels.append({"signals": inputs, "title": "inputs (MVs)", "ylabel": "command"})
    moving = [d for d in config.get("disturbances") or {} if d in header and varies(run, d)]
    if moving:
        panels.append({"signals": moving, "title": "disturbances", "ylabel": "value"})
    scenario = run["manifest"].get("scenario", "")
    return {"title": f"{scenario}: signals by role (the scenario declares no figures)", "panels": panels}


def signals_overlay(run, names):
    """--signals: one panel per signal named."""
    scenario = run["manifest"].get("scenario", "")
    return {"overlay": {"title": f"{scenario}: {', '.join(names)}",
                        "panels": [{"signals": [n], "title": n, "ylabel": n} for n in names]}}


def main(argv):
    parser = argparse.ArgumentParser(prog="arcmas plot", description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="run directories written by arcmas run")
    parser.add_argument("-o", "--out", required=True, help="directory to write the figures into")
    parser.add_argument("--label", action="append", default=[], help="a run's name in the figures, one per run")
    parser.add_argument("--signals", default="", help="comma-separated trajectory columns: one overlay panel each")
    parser.add_argument("--format", default="png", choices=FORMATS, help="the figures' file format")
    parser.add_argument("--from", dest="start", type=float, default=None, help="window start [s]")
    parser.add_argument("--to", dest="end", type=float, default=None, help="window end [s]")
    args = parser.parse_args(argv)
    signals = [s.strip() for s in args.signals.split(",") if s.strip()] if args.signals else []
    if args.label and len(args.label) != len(args.runs):
        print(f"error: --label: {len(args.label)} labels for {len(args.runs)} run directories; "
              "give one per run or none", file=sys.stderr)
        return 2
    try:
        runs = [read_run(r) for r in args.runs]
    except BadInput as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except (OSError, UnicodeDecodeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        print(f"error: matplotlib is missing for {sys.executable} ({e}); "
              "install it with: apt-get install python3-matplotlib", file=sys.stderr)
        return 1
    matplotlib.rcdefaults()
    matplotlib.rcParams.update({"font.family": "DejaVu Sans", "path.simplify": True})
    labels = run_labels(runs, args.label)
    for name in signals:
        if name not in runs[0]["header"]:
            print(f"error: --signals: '{name}' is no column of run {labels[0]}'s trajectory; its columns: "
                  f"{', '.join(c for c in runs[0]['header'] if c != 't')}", file=sys.stderr)
            return 2
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    window = (None if args.start is None else args.start / 3600.0, None if args.end is None else args.end / 3600.0)
    figures = Figures(plt, out, runs, labels, args.format, window)
    figures.overlay(signals_overlay(runs[0], signals) if signals else figure_spec(runs, labels))
    figures.modes()
    figures.winners()
    figures.supervisor()
    index = {"figures": figures.written, "missing": figures.missing}
    if figures.note:
        index["note"] = figures.note
    (out / "figures.json").write_text(json.dumps(index, indent=2) + "\n", encoding="utf-8")
    for entry in figures.written:
        print(out / entry["file"])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
