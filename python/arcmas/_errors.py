"""The exceptions of the arcmas module."""

import re

# "file:line:col: key: message", as every located bad-input line reads.
_LOCATED = re.compile(r"^(?P<file>.*?):(?P<line>\d+):(?P<column>\d+): (?P<rest>.*)$", re.S)
# "--set key=value: key: message", a command-line override's.
_OVERRIDE = re.compile(r"^(?P<file>--set [^:]*): (?P<rest>.*)$", re.S)


class ArcmasError(Exception):
    """Every error the module raises."""


class ConfigError(ArcmasError):
    """Bad input: the line `arcmas` prints before it exits with 2.

    str(error) is that line without its "error: "; ``file``, ``line``,
    ``column`` and ``key`` are its parts (None where the line has none, as
    for a problem with an option rather than a file)."""

    def __init__(self, message):
        super().__init__(message)
        self.message = message
        self.file = self.line = self.column = self.key = None
        m = _LOCATED.match(message) or _OVERRIDE.match(message)
        if m:
            self.file = m.group("file")
            if "line" in m.groupdict():
                self.line = int(m.group("line"))
                self.column = int(m.group("column"))
            key, sep, _ = m.group("rest").partition(": ")
            self.key = key if sep else None


class RunError(ArcmasError):
    """A run (or a command that drives runs) started and failed.

    ``run`` is what the run left, read as `arcmas.load` reads it (None
    when there is no run directory), ``dir`` its directory if it was kept."""

    def __init__(self, message, run=None, dir=None):
        super().__init__(message)
        self.message = message
        self.run = run
        self.dir = dir


class Interrupted(RunError, KeyboardInterrupt):
    """SIGINT (Ctrl-C) or SIGTERM stopped the run at its next event: its
    manifest says "interrupted", its files end at whole lines. A
    KeyboardInterrupt too, so that a notebook or script stops as usual."""


for _cls in (ArcmasError, ConfigError, RunError, Interrupted):
    _cls.__module__ = "arcmas"
