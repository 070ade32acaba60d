"""compare, sweep and collect from Python: the CLI's machinery, its tables as DataFrames."""

import csv
import json

import pandas as pd
import pytest

import arcmas
from conftest import cli, scenario


def csv_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_compare_returns_the_table_the_cli_writes(tmp_path):
    archs = [scenario("arc"), scenario("rule_mas")]
    cli("compare", scenario("case_iib"), *archs, "--set", "duration=600", "--seeds", "1,2", "-j", "2",
        "--out", tmp_path / "cli", "-q")
    table = arcmas.compare(scenario("case_iib"), archs, set={"duration": 600}, seeds=[1, 2], jobs=2,
                           out=tmp_path / "py")
    assert isinstance(table, pd.DataFrame) and table.attrs["dir"] == str(tmp_path / "py")
    expected = csv_rows(tmp_path / "cli" / "table.csv")
    assert list(table.columns) == list(expected[0].keys())
    assert len(table) == len(expected) >= 2
    for row, want in zip(table.to_dict("records"), expected):
        for k, v in want.items():
            got = row[k]
            assert (str(got) == v) or (isinstance(got, float) and v != "" and got == float(v)), (k, got, v)
    # With out=None the same table, and nothing kept.
    again = arcmas.compare(scenario("case_iib"), archs, set={"duration": 600}, seeds="1-2", jobs=2)
    assert again.equals(table) and "dir" not in again.attrs


def test_compare_bad_input_is_a_config_error(tmp_path):
    with pytest.raises(arcmas.ConfigError) as e:
        arcmas.compare(scenario("case_iib"), [scenario("arc")], set={"duration": -1}, out=tmp_path / "c")
    assert e.value.file == "--set duration=-1"


@pytest.fixture
def campaign(tmp_path):
    f = tmp_path / "campaign.yaml"
    f.write_text("name: small\nscenarios: [{}]\narchitectures: [{}, {}]\nseeds: [1, 2]\nset: [duration=120]\n".format(
        scenario("case_iib"), scenario("arc"), scenario("rule_mas")))
    return f


def test_sweep_and_collect(tmp_path, campaign):
    out = tmp_path / "sweep"
    c = arcmas.sweep(campaign, jobs=2, out=out)
    assert c.dir == str(out) and c.counts == {"runs": 4, "complete": 4, "groups": 2}
    assert (out / "campaign.json").is_file() and (out / "summary.csv").is_file()
    assert len(c.runs) == 4 and set(c.runs["status"]) == {"complete"}
    assert sorted(set(c.runs["architecture"])) == ["arc", "rule_mas"]
    # The runs' metrics are those of the run directories.
    plan = json.loads((out / "campaign.json").read_text())
    first = plan["runs"][0]["id"]
    m = arcmas.load(out / "runs" / first).metrics
    row = c.runs[c.runs["id"] == first].iloc[0]
    assert row["iae_C"] == m["iae_C"]
    again = arcmas.collect(out)
    assert again.runs.equals(c.runs) and again.summary.equals(c.summary)
    by_seed = arcmas.collect(out, by="seed")
    assert (out / "summary-by-seed.csv").is_file() and by_seed.counts["groups"] == 2
    # A sweep without out: the same tables, nothing kept.
    mem = arcmas.sweep(campaign, jobs=2)
    assert mem.dir is None and mem.runs.drop(columns=[]).shape == c.runs.shape


def test_collect_of_a_folder_without_a_campaign(tmp_path):
    with pytest.raises(arcmas.ConfigError):
        arcmas.collect(tmp_path)


def test_validate_a_campaign(tmp_path, campaign):
    assert arcmas.validate(campaign) is None
    bad = tmp_path / "bad.yaml"
    bad.write_text(campaign.read_text().replace("seeds: [1, 2]", "seeds: [1, -2]"))
    r = cli("validate", bad, check=False)
    assert r.returncode == 2
    with pytest.raises(arcmas.ConfigError) as e:
        arcmas.validate(bad)
    assert "error: " + str(e.value) in r.stderr and e.value.file == str(bad)
