"""Ctrl-C during arcmas.run: the run stops cleanly, Python gets its handlers back."""

import os
import signal
import textwrap
import threading
import time

import subprocess
import sys

import pytest

import arcmas
from conftest import scenario


def interrupt_when_running(out, sig=signal.SIGINT):
    """A thread that sends @p sig to this process once the run in @p out has
    written part of its trajectory."""

    def send():
        deadline = time.monotonic() + 60
        f = out / "trajectory.csv"
        while time.monotonic() < deadline:
            if f.is_file() and f.stat().st_size > 100_000:
                break
            time.sleep(0.002)
        os.kill(os.getpid(), sig)

    t = threading.Thread(target=send, daemon=True)
    t.start()
    return t


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_the_run_cleanly(tmp_path, sig):
    out = tmp_path / "run"
    before_int, before_term = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    t = interrupt_when_running(out, sig)
    with pytest.raises(arcmas.Interrupted) as e:
        arcmas.run(scenario("mixed_4day"), scenario("arc"), out=out)
    t.join()
    assert isinstance(e.value, KeyboardInterrupt) and isinstance(e.value, arcmas.RunError)
    run = e.value.run
    assert run.status == "interrupted" and run.metrics is None
    assert 0 < len(run.trajectory) < 172800
    assert run.stops_short == {}  # every file ends at a whole line
    # Python's own handlers are back, and work.
    assert signal.getsignal(signal.SIGINT) is before_int is signal.default_int_handler
    assert signal.getsignal(signal.SIGTERM) is before_term
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1)


def test_ctrl_c_in_a_script_ends_it_with_the_run_interrupted(tmp_path):
    # What a terminal's Ctrl-C does to a script that runs arcmas: SIGINT to
    # the process while the engine runs, the GIL released.
    out = tmp_path / "run"
    code = textwrap.dedent("""
        import sys, arcmas
        try:
            arcmas.run(sys.argv[1], sys.argv[2], out=sys.argv[3])
        except arcmas.Interrupted as e:
            print("interrupted", e.run.status, len(e.run.trajectory), flush=True)
            raise
    """)
    p = subprocess.Popen([sys.executable, "-c", code, str(scenario("mixed_4day")), str(scenario("arc")), str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    f = out / "trajectory.csv"
    while time.monotonic() < deadline and p.poll() is None and not (f.is_file() and f.stat().st_size > 100_000):
        time.sleep(0.002)
    assert p.poll() is None, "the run ended before it could be interrupted"
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=60)
    # The uncaught Interrupted ends the script as an error does.
    assert p.returncode in (1, 130, -signal.SIGINT), stderr
    assert stdout.startswith("interrupted interrupted "), stderr
    assert "arcmas.Interrupted: interrupted at t = " in stderr
    m = arcmas.load(out)
    assert m.status == "interrupted"
    assert int(stdout.split()[2]) == len(m.trajectory) > 0
