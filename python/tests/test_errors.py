"""ConfigError and RunError: the lines the CLI prints, as exceptions."""

import pytest

import arcmas
from conftest import cli, scenario


@pytest.fixture
def bad_scenario(tmp_path):
    text = scenario("case_iib").read_text()
    assert "\nduration:" in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("\nduration:", "\nduration_s: 5\nduration:", 1))
    return bad


def cli_error(*args):
    r = cli(*args, check=False)
    assert r.returncode == 2, r.stderr
    lines = [l for l in r.stderr.splitlines() if l.startswith("error: ")]
    assert len(lines) == 1, r.stderr
    return lines[0][len("error: "):]


def test_a_bad_scenario_raises_the_cli_message(bad_scenario, tmp_path):
    printed = cli_error("run", bad_scenario, scenario("arc"), "--out", tmp_path / "r")
    with pytest.raises(arcmas.ConfigError) as e:
        arcmas.run(bad_scenario, scenario("arc"))
    assert str(e.value) == printed
    assert e.value.file == str(bad_scenario)
    assert e.value.line > 1 and e.value.column == 1
    assert "duration_s" in printed
    assert printed.startswith("{}:{}:{}: {}: ".format(e.value.file, e.value.line, e.value.column, e.value.key))
    assert not (tmp_path / "r").exists()


def test_validate_raises_what_validate_prints(bad_scenario):
    printed = cli_error("validate", bad_scenario, scenario("arc"))
    with pytest.raises(arcmas.ConfigError) as e:
        arcmas.validate(bad_scenario, scenario("arc"))
    assert str(e.value) == printed
    printed_alone = cli_error("validate", bad_scenario)
    with pytest.raises(arcmas.ConfigError) as e:
        arcmas.validate(bad_scenario)
    assert str(e.value) == printed_alone
    assert arcmas.validate(scenario("case_iib"), scenario("arc")) is None
    assert arcmas.validate(scenario("arc")) is None


def test_a_bad_override_is_located_at_set():
    printed = cli_error("run", scenario("case_iib"), scenario("arc"), "--set", "duration=-5")
    with pytest.raises(arcmas.ConfigError) as e:
        arcmas.run(scenario("case_iib"), scenario("arc"), set={"duration": -5})
    assert str(e.value) == printed
    assert e.value.file == "--set duration=-5" and e.value.key == "duration"
    assert e.value.line is None and e.value.column is None


def test_a_run_that_fails_raises_run_error(tmp_path):
    # A solver that cannot take a step: the adaptive ERK with a step budget
    # far below what the 2 s grid needs (as the CLI's lifecycle test).
    failing = {"duration": 60, "solver.method": "arkode_erk", "solver.max_step": 0.00001}
    with pytest.raises(arcmas.RunError) as e:
        arcmas.run(scenario("case_iib"), scenario("arc"), set=failing, out=tmp_path / "run")
    assert not isinstance(e.value, (arcmas.ConfigError, KeyboardInterrupt))
    assert "ERKStepEvolve" in str(e.value)
    assert e.value.dir == str(tmp_path / "run")
    assert e.value.run.status == "failed" and e.value.run.metrics is None
    with pytest.raises(arcmas.RunError) as e:
        arcmas.run(scenario("case_iib"), scenario("arc"), set=failing)
    assert e.value.dir is None and e.value.run.dir is None and e.value.run.status == "failed"


def test_an_unwritable_out_is_bad_input(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder\n")
    with pytest.raises(arcmas.ConfigError, match="cannot create"):
        arcmas.run(scenario("case_iib"), scenario("arc"), set={"duration": 60}, out=blocker / "run")


def test_load_of_something_else_is_a_config_error(tmp_path):
    with pytest.raises(arcmas.ConfigError, match="no manifest.json"):
        arcmas.load(tmp_path)
    with pytest.raises(arcmas.ConfigError, match="no such directory"):
        arcmas.load(tmp_path / "absent")
