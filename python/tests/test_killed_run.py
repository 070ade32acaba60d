"""arcmas.load of a run killed outright (SIGKILL): read up to its last whole line."""

import os
import signal
import subprocess
import time

import pytest

import arcmas
from conftest import EXE, scenario


def killed_run(out, *args):
    """`arcmas run` of the 4-day scenario killed with SIGKILL once its
    trajectory has grown past 200 kB (on disk, compressed or not)."""
    p = subprocess.Popen([str(EXE), "run", str(scenario("mixed_4day")), str(scenario("arc")), "--out", str(out), "-q",
                          *args], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and p.poll() is None:
        sizes = [f.stat().st_size for f in out.glob("trajectory.csv*")] if out.is_dir() else []
        if sizes and sizes[0] > 200_000:
            break
        time.sleep(0.005)
    if p.poll() is not None:
        pytest.fail("the run ended before it could be killed")
    p.send_signal(signal.SIGKILL)
    p.wait()
    return out


def same_rows(a, b):
    """Equal names and values, the numbers bit for bit (the text columns'
    widths may differ: they are as wide as their longest value)."""
    if a.dtype.names != b.dtype.names:
        return False
    for n in a.dtype.names:
        x, y = a[n], b[n]
        if x.dtype.kind == "f":
            if x.dtype != y.dtype or x.tobytes() != y.tobytes():
                return False
        elif x.tolist() != y.tolist():
            return False
    return True


@pytest.fixture(scope="module")
def complete(tmp_path_factory):
    return arcmas.run(scenario("mixed_4day"), scenario("arc"))


@pytest.mark.parametrize("compression", ["none", "zstd", "gzip"])
def test_a_killed_run_loads_up_to_its_last_whole_line(tmp_path, complete, compression):
    out = killed_run(tmp_path / "killed", "--set", "outputs.compression=" + compression)
    r = arcmas.load(out)
    assert r.status == "running" and r.metrics is None
    rows = len(r.trajectory)
    assert 0 < rows < len(complete.trajectory)
    # What it wrote is what the complete run wrote, as far as it went.
    assert same_rows(r.trajectory, complete.trajectory[:rows])
    assert complete.orchestrator[: len(r.orchestrator)] == r.orchestrator
    if compression == "none":
        data = (out / "trajectory.csv").read_bytes()
        whole = data[: data.rfind(b"\n") + 1]
        assert rows == whole.count(b"\n") - 1
        if data != whole:
            assert "trajectory.csv" in r.stops_short
    else:
        # A killed writer leaves its stream without its end.
        assert any(name.startswith("trajectory.csv") for name in r.stops_short)
