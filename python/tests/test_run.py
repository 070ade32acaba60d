"""arcmas.run in process against `arcmas run`: the same numbers, the same files."""

import json
import os
import struct

import numpy as np
import pytest

import arcmas
from conftest import cli, scenario


def bits(x):
    return struct.pack("<d", x) if isinstance(x, float) else x


def same_bits(a, b):
    assert a.keys() == b.keys()
    for k in a:
        assert type(a[k]) is type(b[k]) and bits(a[k]) == bits(b[k]), k


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli") / "run"
    cli("run", scenario("case_iib"), scenario("rule_mas"), "--seed", 7, "--set", "duration=3600", "--out", d, "-q")
    return d


def in_process(**kw):
    return arcmas.run(scenario("case_iib"), scenario("rule_mas"), seed=7, set={"duration": 3600}, **kw)


def test_metrics_equal_the_cli_metrics_json_bit_for_bit(cli_run):
    r = in_process()
    with open(cli_run / "metrics.json") as f:
        from_cli = json.load(f)
    assert len(from_cli) > 10
    same_bits(r.metrics, from_cli)
    assert r.metrics["iae_C"] > 0


def test_load_of_a_cli_run_equals_the_in_process_run(cli_run):
    r = in_process()
    loaded = arcmas.load(cli_run)
    assert r.status == loaded.status == "complete"
    same_bits(r.metrics, loaded.metrics)
    assert r.trajectory.dtype == loaded.trajectory.dtype
    assert len(r.trajectory) == 1800
    assert r.trajectory.tobytes() == loaded.trajectory.tobytes()
    assert sorted(r.agents) == sorted(loaded.agents) == ["cc_1000", "cc_3000", "tc_0", "tc_20", "tc_5", "tc_heater"]
    for name in r.agents:
        assert r.agents[name] == loaded.agents[name] and r.agents[name]
    assert r.orchestrator == loaded.orchestrator and r.orchestrator
    # Every file but the manifest byte-identical: the sizes and hashes the
    # manifests record of them are equal.
    assert r.manifest["files"] == loaded.manifest["files"]
    no_wall = lambda m: {k: v for k, v in m.items() if k != "wall"}
    assert no_wall(r.manifest) == no_wall(loaded.manifest)
    assert r.dir is None and loaded.dir == str(cli_run)


def test_trajectory_columns_are_the_csv_columns(cli_run):
    t = arcmas.load(cli_run).trajectory
    with open(cli_run / "trajectory.csv") as f:
        header = f.readline().rstrip("\n").split(",")
        second = f.readline().rstrip("\n").split(",")
    assert list(t.dtype.names) == header
    assert t["t"][0] == 0.0 and t["t"][-1] == 3598.0
    for name, text in zip(header, second):
        if t.dtype[name].kind == "f":
            assert t[name][0] == (float(text) if text else t[name][0]) or np.isnan(t[name][0])
        else:
            assert t[name][0] == text
    frame = t.to_pandas()
    assert list(frame.columns) == header and len(frame) == len(t)
    assert frame["T"].iloc[-1] == t["T"][-1]


def test_nothing_stays_on_disk_with_out_none(private_tmp, tmp_path):
    before = set(os.listdir(tmp_path))
    r = in_process()
    assert r.dir is None and len(r.trajectory) == 1800
    assert os.listdir(private_tmp) == []
    assert set(os.listdir(tmp_path)) == before
    assert not os.path.exists("runs/case_iib-rule_mas-7")


def test_out_keeps_the_run_directory_and_force_replaces_it(tmp_path, cli_run):
    d = tmp_path / "kept"
    r = in_process(out=d)
    assert r.dir == str(d) and (d / "manifest.json").is_file()
    assert (d / "trajectory.csv").read_bytes() == (cli_run / "trajectory.csv").read_bytes()
    with pytest.raises(arcmas.ConfigError):
        in_process(out=d)
    in_process(out=d, force=True)


def test_outputs_and_compressed_files(tmp_path, cli_run):
    z = in_process(out=tmp_path / "z", outputs={"compression": "zstd"})
    assert (tmp_path / "z" / "trajectory.csv.zst").is_file()
    reloaded = arcmas.load(tmp_path / "z")
    plain = arcmas.load(cli_run)
    assert reloaded.trajectory.tobytes() == plain.trajectory.tobytes() == z.trajectory.tobytes()
    assert reloaded.agents["tc_5"] == plain.agents["tc_5"]
    m = in_process(outputs="metrics")
    assert len(m.trajectory) == 0 and m.orchestrator == [] and m.agents == {}
    assert m.trajectory.to_pandas().empty
    same_bits(m.metrics, plain.metrics)


def test_set_takes_python_values():
    r = arcmas.run(scenario("case_iib"), scenario("rule_mas"), seed=7,
                   set={"duration": 600, "agents.tc_5.params.rate_max": 5.5})
    assert r.trajectory["t"][-1] == 598.0
    assert r.manifest["overrides"] == ["duration=600", "agents.tc_5.params.rate_max=5.5"]
    with pytest.raises(ValueError):
        arcmas.run(scenario("case_iib"), scenario("rule_mas"), seed=-1)


def test_the_gil_is_released_while_the_engine_runs(tmp_path):
    import threading
    import time

    from arcmas import _arcmas

    stamps = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            stamps.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    try:
        # The engine alone, without the Python that reads its files.
        t0 = time.perf_counter()
        r = _arcmas.run(str(scenario("mixed_4day")), str(scenario("arc")), ["outputs.level=metrics"], None,
                        str(tmp_path / "r"), False)
        t1 = time.perf_counter()
    finally:
        stop.set()
        t.join()
    assert r["status"] == "complete" and t1 - t0 > 0.05
    # Were the GIL held, the ticking thread would stand still meanwhile.
    middle = [s for s in stamps if t0 + 0.25 * (t1 - t0) < s < t1 - 0.25 * (t1 - t0)]
    assert len(middle) > 10, (len(middle), t1 - t0)


def test_runs_from_two_threads_give_the_sequential_numbers():
    from concurrent.futures import ThreadPoolExecutor

    alone = in_process().metrics
    with ThreadPoolExecutor(2) as pool:
        results = list(pool.map(lambda _: in_process().metrics, range(2)))
    for m in results:
        same_bits(m, alone)


def test_a_log_as_a_frame(cli_run):
    r = arcmas.load(cli_run)
    f = arcmas.frame(r.agents["tc_5"])
    assert len(f) == len(r.agents["tc_5"]) and "detail.u_rule" in f.columns
    assert f["u"].tolist() == [rec["u"] for rec in r.agents["tc_5"]]
