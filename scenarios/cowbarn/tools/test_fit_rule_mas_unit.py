"""fit_rule_mas.py's objective, parameters and sample, and what it shares
with fit_reconstruction.py (fit_common.py), on fixed inputs, without a run."""

import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

import fit_common  # noqa: E402
import fit_rule_mas as fit  # noqa: E402

PAPER = {"iae_C": 4.21e7, "hours_C_above_1050": 8.50, "hours_T_below_3p5": 3.67, "heater_kWh": 422.0,
         "mode_flips": 132.0, "mode_flips_T": 132.0}


def test_the_papers_row_costs_nothing():
    assert fit.cost_of(PAPER) == 0.0
    assert fit.worst_of(PAPER) == 0.0


def test_each_residual_is_divided_by_its_own_band_and_squared():
    m = dict(PAPER)
    m["iae_C"] = 4.21e7 * 1.10             # +10 %, its band: +1
    m["hours_C_above_1050"] = 8.50 * 0.85  # -15 %, its band: -1
    m["hours_T_below_3p5"] = 3.67 * 1.30   # +30 %, twice its band: +2
    m["mode_flips"] = 165.0                # +25 %: +1
    m["mode_flips_T"] = 66.0               # -50 %: -2
    t = fit.terms(m)
    assert t["iae_C"] == pytest.approx(1.0)
    assert t["hours_C_above_1050"] == pytest.approx(-1.0)
    assert t["hours_T_below_3p5"] == pytest.approx(2.0)
    assert t["heater_kWh"] == 0.0
    assert fit.cost_of(m) == pytest.approx(1 + 1 + 4 + 0 + 1 + 4)
    assert fit.worst_of(m) == pytest.approx(2.0)


def test_heater_band_is_five_percent_and_flips_count_twice():
    m = dict(PAPER, heater_kWh=422.0 * 1.05)
    assert fit.cost_of(m) == pytest.approx(1.0)
    # A wider or moved band that relabels tc_5's mode lowers the reported
    # flips only: the classifier's column still costs.
    m = dict(PAPER, mode_flips=132.0 * 0.75, mode_flips_T=132.0 * 1.5)
    assert fit.cost_of(m) == pytest.approx(1.0 + 4.0)
    # Columns the fit leaves out do not enter the objective.
    assert fit.cost_of(dict(PAPER, hours_T_above_20=0.0, hours_T_below_0=9.0)) == 0.0


def test_compare_table_is_read_as_median_min_max(tmp_path):
    p = tmp_path / "table.csv"
    p.write_text("architecture,file,backends,stand_in,seeds,completed,iae_C_median,iae_C_min,iae_C_max,"
                 "mode_flips_median,mode_flips_min,mode_flips_max,failures\n"
                 "rule_mas,rule_mas.yaml,none (no LLM),false,8,8,4.2e7,4.1e7,4.4e7,131.5,120,140,\n")
    t = fit_common.read_table(p)
    assert t == {"iae_C": (4.2e7, 4.1e7, 4.4e7), "mode_flips": (131.5, 120.0, 140.0)}
    p.write_text(p.read_text().replace(",8,8,", ",8,7,"))
    with pytest.raises(ValueError, match="7 of 8 runs completed"):
        fit_common.read_table(p)


def test_parameters_reach_the_agents_of_their_kind():
    s = fit.sets_of({"pb_T": 2.5, "rate_fan": 3.0, "rate_heater": 7.0,
                     "offset_fan_T": 0.25, "offset_heater": 0.75, "offset_C": 0.125})
    assert sorted(x for x in s if ".pb=" in x) == sorted(
        f"agents.{a}.params.pb=2.5" for a in ("tc_5", "tc_20", "tc_0", "tc_heater"))
    assert sorted(x for x in s if "rate_max=3" in x) == sorted(
        f"agents.{a}.params.rate_max=3" for a in ("tc_5", "cc_1000", "tc_20", "tc_0", "cc_3000"))
    assert [x for x in s if "rate_max=7" in x] == ["agents.tc_heater.params.rate_max=7"]
    assert sorted(x for x in s if "band_offset=0.25" in x) == sorted(
        f"agents.{a}.params.band_offset=0.25" for a in ("tc_5", "tc_20", "tc_0"))
    assert [x for x in s if "band_offset=0.75" in x] == ["agents.tc_heater.params.band_offset=0.75"]
    assert sorted(x for x in s if "band_offset=0.125" in x) == sorted(
        f"agents.{a}.params.band_offset=0.125" for a in ("cc_1000", "cc_3000"))
    # Every agent gets each of its parameters once.
    assert len(s) == 4 + 5 + 1 + 6
    # The paper's band of cc_1000 and cc_3000's are not fitted.
    assert not any(x.startswith(("agents.cc_1000.params.pb", "agents.cc_3000.params.pb")) for x in s)


def test_search_axes_map_onto_the_bounds():
    assert fit.value_of(0.0, 0.5, 20.0, "log") == pytest.approx(0.5)
    assert fit.value_of(1.0, 0.5, 20.0, "log") == pytest.approx(20.0)
    assert fit.value_of(0.5, 0.5, 20.0, "log") == pytest.approx((0.5 * 20.0) ** 0.5)
    assert fit.value_of(0.5, 0.5, 4.0, "lin") == pytest.approx(2.25)
    for lo, hi, ax in [(0.5, 20.0, "log"), (0.5, 4.0, "lin"), (0.0, 1.0, "lin")]:
        assert fit.value_of(fit.coordinate_of(1.5 * lo + 0.25, lo, hi, ax), lo, hi, ax) == pytest.approx(1.5 * lo + 0.25)


def test_the_search_starts_at_the_previous_fit_with_centred_bands():
    x = tuple(fit.coordinate_of(fit.PREVIOUS[n], lo, hi, ax) for n, lo, hi, ax in fit.PARAMS)
    assert fit.point(x) == fit.PREVIOUS
    assert fit.PREVIOUS["offset_fan_T"] == fit.PREVIOUS["offset_heater"] == fit.PREVIOUS["offset_C"] == 0.5


def test_the_sample_is_deterministic_inside_the_cube_and_spread_over_every_axis():
    a = fit.low_discrepancy(200, 6)
    assert a == fit.low_discrepancy(200, 6)
    assert len(set(a)) == 200
    assert all(0.0 <= c < 1.0 for p in a for c in p)
    for k in range(6):
        # Every tenth of every axis holds between 10 and 30 of the 200 points.
        counts = [sum(1 for p in a if j / 10 <= p[k] < (j + 1) / 10) for j in range(10)]
        assert min(counts) >= 10 and max(counts) <= 30, (k, counts)
    # No two axes move together (a Halton sequence's high bases do, early on).
    for i in range(6):
        for j in range(i + 1, 6):
            mi = sum(p[i] for p in a) / 200
            mj = sum(p[j] for p in a) / 200
            cov = sum((p[i] - mi) * (p[j] - mj) for p in a) / 200
            assert abs(cov / (1 / 12)) < 0.2, (i, j)


def test_compass_walks_to_a_bowls_bottom_within_the_bounds(capsys):
    calls = []

    def evaluate(xs):
        calls.extend(xs)
        return [(x[0] - 0.3) ** 2 + (x[1] - 1.4) ** 2 for x in xs]

    x, best = fit_common.compass(evaluate, (0.5, 0.5), evaluate([(0.5, 0.5)])[0], 0.25, 1.0 / 64, lambda: True)
    assert x[0] == pytest.approx(0.3, abs=1.0 / 64)
    assert x[1] == 1.0  # the bottom lies past the bound: the search stops on it
    assert best == pytest.approx(evaluate([x])[0])
    assert all(0.0 <= c <= 1.0 for p in calls for c in p)
    assert "move" in capsys.readouterr().out
    # It stops when told to.
    n = len(calls)
    fit_common.compass(evaluate, (0.5, 0.5), 1.0, 0.25, 1.0 / 64, lambda: False)
    assert len(calls) == n


def test_find_cli_names_the_tool_when_there_is_none(monkeypatch, tmp_path):
    monkeypatch.setattr(fit_common, "ROOT", tmp_path)
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(SystemExit, match="fit_rule_mas: cannot find the arcmas CLI"):
        fit_common.find_cli("fit_rule_mas")


def test_start_values_override_the_previous_fit_and_are_checked():
    assert fit.start_values(None) == fit.PREVIOUS
    v = fit.start_values("offset_C=0.2, pb_T=3")
    assert v == dict(fit.PREVIOUS, offset_C=0.2, pb_T=3.0)
    with pytest.raises(SystemExit, match="unknown parameter 'pb'"):
        fit.start_values("pb=3")
    with pytest.raises(SystemExit, match=r"offset_C=1.5 is outside \[0.0, 1.0\]"):
        fit.start_values("offset_C=1.5")
