#!/usr/bin/env python3
"""Fit the rule agents' unstated parameters to the paper's 4-day Rule-MAS row.

    scenarios/cowbarn/tools/fit_rule_mas.py [--evals N] [--sample N] [--start NAME=VALUE,...]
                                            [--step S] [--jobs 2] [--cli PATH]
    scenarios/cowbarn/tools/fit_rule_mas.py --check [ARCH.yaml] [--seeds 1-8]

The paper gives the Rule-MAS results on the 4-day scenario (IAE_C 4.21e7,
C>1050 8.50 h, T<3.5 3.67 h, heater 422 kWh, 132 mode flips) and the band of
cc_1000 (100 ppm), but no other band, no slew limit, and not where a band
sits about its setpoint. Six parameters are free here, one value each for
every agent of its kind and every scenario:

    pb_T           the proportional band of the four temperature agents
                   (tc_5, tc_20, tc_0, tc_heater) [K]             in [0.5, 4]
    rate_fan       the slew limit of the five fan agents [%/min]  in [0.5, 20]
    rate_heater    the slew limit of the heater agent [%/min]     in [0.5, 20]
    offset_fan_T   band_offset of the fan's temperature agents
                   (tc_5, tc_20, tc_0)                            in [0, 1]
    offset_heater  band_offset of the heater agent (tc_heater)    in [0, 1]
    offset_C       band_offset of the CO2 agents (cc_1000, cc_3000) in [0, 1]

band_offset is the fraction of the band on the safe side of the setpoint:
0.5 centres it (rule_mas.yaml), 0 is the droop of a bare proportional
controller (the agent asks u_idle at its setpoint and everything a band
past it), 1 asks everything at the setpoint. The paper's "bare
proportional" Rule-MAS and its high violation hours suggest a band below
0.5, but the paper does not say, so the fit decides. cc_1000 keeps the
paper's 100 ppm band and cc_3000 its 300 ppm (it never acts on the 4-day
scenario, so the row cannot tell its band; it shares cc_1000's offset).
20 %/min is the top of both rates because at the 5 min poll it lets a
request cross the whole range in one poll: above it the limit no longer
acts. The rates are searched on a logarithmic axis, the rest on linear ones.

Every evaluation is one `arcmas compare` of mixed_4day.yaml with
rule_mas.yaml, the parameters as --set overrides, seeds 1-8, metrics-only
outputs. The objective is the MEDIAN over the eight seeds of each column,
not seed 11: the paper's row is one run with its own noise draw, which our
seed 11 does not reproduce (another generator), so a single seed would fit
our draw's accidents; the median is what the parameters give, and the
seed range says how far one run strays from it.

Objective: the sum of the squared residuals, each divided by its band
(IAE_C +-10 %, C>1050 and T<3.5 +-15 %, heater +-5 %, flips +-25 %), over
six columns: the five of the row, the flips counted twice, as tc_5 reports
them (`mode_flips`) and with the fixed classifier (`mode_flips_T`:
`mode_flips` on the measured T, 1 K band about 5 degC, no agent), so that a
wider or moved band cannot lower the flips by relabelling alone. A point is
in the band when every term is at most 1 (printed as "worst"). T<0 (0 h in
the paper and here) and T>20 (35.75 h; out of reach of the reconstruction:
A gives 27.4 h against its 32.42) are left out.

The search: the point of the previous, three-parameter fit (offsets 0.5),
or the --start values, then an even sample of the six axes (--sample
points of a low-discrepancy sequence), then a bounded compass search
(fit_common.compass, first step --step) from the best point so far. It
prints every evaluation (its parameters, cost and six
medians), then the best point, its row beside the paper's with the
residuals, and the --set values. --check runs an architecture file as it
is (default rule_mas_calibrated.yaml) and prints its row and residuals.
Deterministic: the same binary gives the same fit. Standard library only.
"""
import argparse
import math
import sys
import tempfile

from fit_common import SCEN, Cli, compass, find_cli, read_table  # noqa: F401 (read_table: the tests use it)

# The fixed classifier the issue asks the flips to be counted with too.
MODE_FLIPS_T = ("metrics.mode_flips_T={kind: mode_flips, signal: T, on: measured, ref: 5, pb: 1, "
                "constraint: lower}")

# metric (as in metrics.json), the paper's 4-day Rule-MAS figure, the band
# as a fraction of it
TARGETS = [
    ("iae_C", 4.21e7, 0.10),
    ("hours_C_above_1050", 8.50, 0.15),
    ("hours_T_below_3p5", 3.67, 0.15),
    ("heater_kWh", 422.0, 0.05),
    ("mode_flips", 132.0, 0.25),
    ("mode_flips_T", 132.0, 0.25),
]
# Reported beside the fitted columns, not fitted (see the docstring).
SHOWN = [("hours_T_below_0", 0.0), ("hours_T_above_20", 35.75), ("selector_switches", None)]

TEMPERATURE_AGENTS = ["tc_5", "tc_20", "tc_0", "tc_heater"]
FAN_AGENTS = ["tc_5", "cc_1000", "tc_20", "tc_0", "cc_3000"]
FAN_TEMPERATURE_AGENTS = ["tc_5", "tc_20", "tc_0"]
CO2_AGENTS = ["cc_1000", "cc_3000"]

# name, low, high, axis
PARAMS = [
    ("pb_T", 0.5, 4.0, "lin"),
    ("rate_fan", 0.5, 20.0, "log"),
    ("rate_heater", 0.5, 20.0, "log"),
    ("offset_fan_T", 0.0, 1.0, "lin"),
    ("offset_heater", 0.0, 1.0, "lin"),
    ("offset_C", 0.0, 1.0, "lin"),
]
# The previous fit's point (three parameters, the bands centred): where the
# search starts, so that it can only improve on it.
PREVIOUS = {"pb_T": 1.12, "rate_fan": 3.162, "rate_heater": 0.5,
            "offset_fan_T": 0.5, "offset_heater": 0.5, "offset_C": 0.5}


def fmt_num(x):
    return f"{x:.4g}"


def value_of(x, lo, hi, axis):
    """A search coordinate x in [0, 1] as the parameter's value."""
    if axis == "log":
        return math.exp(math.log(lo) + x * (math.log(hi) - math.log(lo)))
    return lo + x * (hi - lo)


def coordinate_of(v, lo, hi, axis):
    """The inverse of value_of."""
    if axis == "log":
        return (math.log(v) - math.log(lo)) / (math.log(hi) - math.log(lo))
    return (v - lo) / (hi - lo)


def point(x):
    return {n: float(fmt_num(value_of(x[i], lo, hi, ax))) for i, (n, lo, hi, ax) in enumerate(PARAMS)}


def low_discrepancy(n, dims):
    """@p n points spread evenly over [0, 1]^dims, rounded to 6 digits:
    the additive recurrence x_i = frac(1/2 + i a) with a_k = phi^-k, phi the
    root of phi^(dims+1) = phi + 1 (Roberts' R_d sequence). Deterministic,
    and unlike a Halton sequence its high axes are not correlated over the
    first few hundred points."""
    phi = 2.0
    for _ in range(60):  # the fixed point of phi = (1 + phi)^(1 / (dims + 1))
        phi = (1.0 + phi) ** (1.0 / (dims + 1))
    a = [phi ** -(k + 1) for k in range(dims)]
    return [tuple(round((0.5 + i * a[k]) % 1.0, 6) for k in range(dims)) for i in range(1, n + 1)]


def start_values(text):
    """PREVIOUS with the NAME=VALUE,... of @p text (None: PREVIOUS itself);
    a name that is not a parameter, or a value outside its bounds, ends the
    tool."""
    values = dict(PREVIOUS)
    bounds = {n: (lo, hi) for n, lo, hi, _ in PARAMS}
    for item in (text.split(",") if text else []):
        name, _, value = item.partition("=")
        name = name.strip()
        if name not in bounds:
            sys.exit(f"fit_rule_mas: --start: unknown parameter '{name}'; expected one of {', '.join(bounds)}")
        v = float(value)
        if not bounds[name][0] <= v <= bounds[name][1]:
            sys.exit(f"fit_rule_mas: --start: {name}={value} is outside [{bounds[name][0]}, {bounds[name][1]}]")
        values[name] = v
    return values


def sets_of(p):
    """The --set overrides of rule_mas.yaml that give the parameters @p p."""
    s = [f"agents.{a}.params.pb={fmt_num(p['pb_T'])}" for a in TEMPERATURE_AGENTS]
    s += [f"agents.{a}.params.rate_max={fmt_num(p['rate_fan'])}" for a in FAN_AGENTS]
    s.append(f"agents.tc_heater.params.rate_max={fmt_num(p['rate_heater'])}")
    s += [f"agents.{a}.params.band_offset={fmt_num(p['offset_fan_T'])}" for a in FAN_TEMPERATURE_AGENTS]
    s.append(f"agents.tc_heater.params.band_offset={fmt_num(p['offset_heater'])}")
    s += [f"agents.{a}.params.band_offset={fmt_num(p['offset_C'])}" for a in CO2_AGENTS]
    return s


def terms(medians):
    """Each fitted column's residual divided by its band."""
    return {k: (medians[k] - paper) / (band * paper) for k, paper, band in TARGETS}


def cost_of(medians):
    """The objective: the sum of the squared band-normalised residuals."""
    return sum(t * t for t in terms(medians).values())


def worst_of(medians):
    """The largest |residual| / band: at most 1 when every column is in band."""
    return max(abs(t) for t in terms(medians).values())


class Runner:
    """One evaluation: `arcmas compare` of the 4-day scenario and @p arch
    with the fitted and shown columns in its table."""

    def __init__(self, cli, workdir, seeds, jobs):
        self.cli, self.seeds, self.jobs = Cli(cli, workdir, "fit_rule_mas"), seeds, jobs

    def table(self, arch, sets, tag):
        report = [k for k, _, _ in TARGETS] + [k for k, _ in SHOWN]
        fixed = ["outputs.level=metrics", MODE_FLIPS_T,
                 "report=[" + ", ".join(f"{{metric: {k}}}" for k in report) + "]"]
        return self.cli.compare(SCEN / "mixed_4day.yaml", arch, fixed + list(sets), tag, self.seeds, self.jobs)


def report(t):
    lines = [f"{'metric':<20} {'paper':>10} {'band':>9} {'median':>10} {'[min - max]':>22} "
             f"{'resid/band':>10} {'in band':>7}"]
    for k, paper, band in TARGETS:
        med, lo, hi = t[k]
        r = (med - paper) / (band * paper)
        lines.append(f"{k:<20} {paper:>10.4g} {band * paper:>9.3g} {med:>10.4g} "
                     f"{'[' + fmt_num(lo) + ' - ' + fmt_num(hi) + ']':>22} {r:>+10.3f} "
                     f"{'yes' if abs(r) <= 1 else 'NO':>7}")
    for k, paper in SHOWN:
        med, lo, hi = t[k]
        lines.append(f"{k:<20} {'' if paper is None else fmt_num(paper):>10} {'(not fitted)':>9} "
                     f"{med:>10.4g} {'[' + fmt_num(lo) + ' - ' + fmt_num(hi) + ']':>22}")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--evals", type=int, default=700, help="largest number of evaluations (default 700)")
    ap.add_argument("--sample", type=int, default=250, help="points of the even sample (default 250)")
    ap.add_argument("--jobs", type=int, default=2, help="runs at once within an evaluation (default 2)")
    ap.add_argument("--seeds", default="1-8", help="seeds of every evaluation (default 1-8)")
    ap.add_argument("--check", nargs="?", const=str(SCEN / "rule_mas_calibrated.yaml"), default=None,
                    metavar="ARCH", help="run ARCH as it is and report (default rule_mas_calibrated.yaml)")
    ap.add_argument("--start", default=None, metavar="NAME=VALUE,...",
                    help="start from these values (the others from the previous fit) instead of the previous fit")
    ap.add_argument("--step", type=float, default=1.0 / 8, help="the compass search's first step (default 1/8)")
    ap.add_argument("--cli", default=None)
    args = ap.parse_args()

    with tempfile.TemporaryDirectory(prefix="arcmas-fit-rule-") as tmp:
        run = Runner(args.cli or find_cli("fit_rule_mas"), tmp, args.seeds, args.jobs)
        if args.check:
            t = run.table(args.check, [], "check")
            medians = {k: v[0] for k, v in t.items()}
            print(report(t))
            print(f"cost {cost_of(medians):.4f}  worst {worst_of(medians):.3f}")
            return

        base = SCEN / "rule_mas.yaml"
        cache = {}

        def evaluate_one(x):
            if x not in cache:
                p = point(x)
                t = run.table(base, sets_of(p), f"e{len(cache)}")
                medians = {k: v[0] for k, v in t.items()}
                cache[x] = (cost_of(medians), worst_of(medians), t)
                print(f"eval {len(cache):4d} " + " ".join(f"{n} {fmt_num(v):>6}" for n, v in p.items()) +
                      f"  cost {cache[x][0]:9.3f} worst {cache[x][1]:6.3f}  " +
                      " ".join(f"{k} {fmt_num(medians[k])}" for k, _, _ in TARGETS), flush=True)
            return cache[x][0]

        first = start_values(args.start)
        start = tuple(round(coordinate_of(first[n], lo, hi, ax), 6) for n, lo, hi, ax in PARAMS)
        for x in [start] + low_discrepancy(args.sample, len(PARAMS)):
            if len(cache) >= args.evals:
                break
            evaluate_one(x)
        x = min(cache, key=lambda k: cache[k][0])
        print(f"sample best cost {cache[x][0]:.4f}", flush=True)

        x, best = compass(lambda xs: [evaluate_one(y) for y in xs], x, cache[x][0], args.step, 1.0 / 128,
                          lambda: len(cache) < args.evals)

        p = point(x)
        t = cache[x][2]
        print(f"\nbest cost {best:.4f} (worst {cache[x][1]:.3f}) after {len(cache)} evaluations "
              f"of seeds {args.seeds}")
        print("parameters (value, bounds):")
        for i, (n, lo, hi, ax) in enumerate(PARAMS):
            at = " (at a bound)" if x[i] in (0.0, 1.0) else ""
            print(f"  {n:<14} {fmt_num(p[n]):>8}   [{fmt_num(lo)}, {fmt_num(hi)}] {ax}{at}")
        print(report(t))
        print("--set values (on rule_mas.yaml):")
        for s in sets_of(p):
            print(f"  {s}")


if __name__ == "__main__":
    main()
