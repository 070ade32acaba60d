"""What the module's tests share: the source tree, the CLI, a private TMPDIR."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

SOURCE = Path(os.environ.get("ARCMAS_SOURCE_DIR", Path(__file__).resolve().parents[2]))
BINARY = Path(os.environ.get("ARCMAS_BINARY_DIR", SOURCE / "build" / "release"))
EXE = Path(os.environ.get("ARCMAS_EXE", BINARY / "bin" / "arcmas"))
COWBARN = SOURCE / "scenarios" / "cowbarn"


def scenario(name):
    return COWBARN / (name + ".yaml")


def cli(*args, check=True):
    """The arcmas command with @p args; its CompletedProcess (text)."""
    r = subprocess.run([str(EXE), *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError("arcmas {} exited {}:\n{}{}".format(" ".join(map(str, args)), r.returncode,
                                                                   r.stdout, r.stderr))
    return r


def python(code, env=None, **kw):
    """@p code run by this interpreter in a new process (the same PYTHONPATH)."""
    e = dict(os.environ)
    e.update(env or {})
    return subprocess.Popen([sys.executable, "-c", code], env=e, text=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, **kw)


@pytest.fixture
def private_tmp(tmp_path, monkeypatch):
    """TMPDIR pointed at an empty folder of the test's own, so that what
    the module leaves in the temporary folder can be seen."""
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    monkeypatch.setenv("TMPDIR", str(scratch))
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", None)
    return scratch
