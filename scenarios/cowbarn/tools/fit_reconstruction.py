#!/usr/bin/env python3
"""Fit the free parameters of a reconstructed scenario to the paper's A row.

    scenarios/cowbarn/tools/fit_reconstruction.py mixed_4day|harsh_day [--evals N] [--jobs 2]
                                [--start current|center] [--cli PATH]
    scenarios/cowbarn/tools/fit_reconstruction.py mixed_4day|harsh_day --check

The paper does not give the outdoor profile, the CO2-burst size or the
door-event size of its 4-day and harsh-day scenarios. Each is a parameter
here, bounded by what the paper does say; Architecture A (arc.yaml) is run
through the real CLI with the parameters as --set overrides of the shipped
scenario file, and a bounded compass search (two trial runs at a time)
minimises the sum of squared residuals, each divided by its band:
hours +-10 % (+-0.1 h where the paper's figure is under 1 h), energies and
IAE +-5 %, counts +-25 %.

It prints every evaluation's cost, then the best point, its metrics beside
the targets with the residuals, and the YAML values to write into the
scenario file. --check runs the scenario file as it is and prints the
residuals only. Deterministic: the same binary gives the same fit.
Standard library only.
"""
import argparse
import concurrent.futures
import tempfile

# This file lives in scenarios/cowbarn/tools/: the fit is about the barn's
# scenarios, so it stays beside them.
from fit_common import SCEN, Cli, compass, find_cli


def band_hours(paper):
    return 0.1 if paper < 1.0 else 0.10 * paper


def band_rel(frac):
    return lambda paper: frac * paper


# metric name in metrics.json, the paper's A figure, its band
MIXED_TARGETS = [
    ("iae_C", 3.45e7, band_rel(0.05)),
    ("hours_C_above_1050", 0.33, band_hours),
    ("hours_T_below_3p5", 0.17, band_hours),
    ("hours_T_below_0", 0.00, band_hours),
    ("hours_T_above_20", 32.42, band_hours),
    ("heater_kWh", 103.0, band_rel(0.05)),
    ("mode_flips", 22, band_rel(0.25)),
]
HARSH_TARGETS = [
    ("iae_C", 3.3488743e7, band_rel(0.05)),
    ("hours_C_above_1050", 15.89, band_hours),
    ("hours_C_above_3000", 0.0, band_hours),
    ("hours_T_below_3p5", 15.73, band_hours),
    ("hours_T_below_0", 5.16, band_hours),
    ("heater_kWh", 873.7, band_rel(0.05)),
    ("fan_hours", 8.14, band_hours),
    ("selector_switches", 369, band_rel(0.25)),
]


def fmt_num(x):
    return f"{x:.6g}"


# ---- mixed_4day -------------------------------------------------------------
# The daily outdoor profile: a low at 05:00 and a high at 15:00 every day,
# piecewise linear between them; the run starts and ends half way between
# the first day's (last day's) low and high.
# Bounds: day 1 is the winter day whose low the paper gives as -5 (the
# table's floor), -10 (the harsh-day section) and -15 degC (the scenario
# table): lo1 in [-15, -5]. Day 3 is the summer day with the +20 degC
# ceiling: hi3 in [15, 20]; no day goes above +20 or below -15. Day 2 is a
# transition, day 4 a summer cool-down. The bursts ("one in each regime",
# 06:00-08:00 on days 1 and 3) are at most the herd's own 80 x 5e-5 m3/s;
# the door event (10 min at 14:00 on day 4) adds at most 10 000 W/K.
# The starting point (the last column) is a hand estimate from the plant's
# balances, not a fitted value: the A row's low IAE_C with 32 h above 20 degC
# asks for hours in which cc_1000 pins C at 1000 ppm (T_out around -3 to
# -5 degC, where the fan that holds T at 5 degC lets C rise past 1000 ppm)
# and for warm days whose lows stay above about 16 degC (full fan keeps T
# about 4 K above T_out with 80 cows).
MIXED_PARAMS = [
    ("lo1", -15.0, -5.0, -5.0),
    ("hi1", -5.0, 10.0, -3.0),
    ("lo2", -15.0, 10.0, -5.0),
    ("hi2", 0.0, 20.0, 2.0),
    ("lo3", 0.0, 20.0, 16.0),
    ("hi3", 15.0, 20.0, 20.0),
    ("lo4", 0.0, 20.0, 14.0),
    ("hi4", 5.0, 20.0, 20.0),
    ("burst1", 0.0, 4.0e-3, 2.0e-3),
    ("burst3", 0.0, 4.0e-3, 2.0e-3),
    ("door", 0.0, 1.0e4, 5.0e3),
]


def mixed_knots(p):
    lo = [p["lo1"], p["lo2"], p["lo3"], p["lo4"]]
    hi = [p["hi1"], p["hi2"], p["hi3"], p["hi4"]]
    knots = [(0, 0.5 * (lo[0] + hi[0]))]
    for d in range(4):
        knots.append((24 * d + 5, lo[d]))
        knots.append((24 * d + 15, hi[d]))
    knots.append((96, 0.5 * (lo[3] + hi[3])))
    return knots


def mixed_sets(p):
    knots = ", ".join(f"[{t} h, {fmt_num(v)}]" for t, v in mixed_knots(p))
    return [
        f"disturbances.T_out.knots=[{knots}]",
        "disturbances.q_co2_extra.sum=["
        f"{{pulse: {{start: 6 h, duration: 2 h, amplitude: {fmt_num(p['burst1'])}}}}}, "
        f"{{pulse: {{start: 54 h, duration: 2 h, amplitude: {fmt_num(p['burst3'])}}}}}]",
        f"disturbances.UA_extra.pulse={{start: 86 h, duration: 10 min, amplitude: {fmt_num(p['door'])}}}",
    ]


# ---- harsh_day --------------------------------------------------------------
# "T_out ramps to -25 degC and is held for an 8-hour deep-cold window
# straddling the unmeasured CO2 burst" (06:00-08:00): the hold is fixed at
# -25 degC for 8 h, its start free in [0 h, 6 h] so that it covers the
# burst. Before and after it the nominal first day's levels: the midnight
# level and the level it recovers to in [-15, 0] degC (the paper's 4-day
# lows), ramps of 1-6 h down and 1-8 h up. The burst and the door event as
# on the nominal day, sizes bounded as there. The heater is the paper's
# 50 kW; the run starts after a 1 h warm-up.
HARSH_PARAMS = [
    ("t_pre", -15.0, 0.0, -5.0),
    ("hold_start", 0.0, 6.0, 3.0),
    ("ramp_down", 1.0, 6.0, 3.0),
    ("ramp_up", 1.0, 8.0, 4.0),
    ("t_post", -15.0, 0.0, -5.0),
    ("burst", 0.0, 4.0e-3, 2.0e-3),
    ("door", 0.0, 1.0e4, 5.0e3),
]


def harsh_knots(p):
    s = p["hold_start"]
    knots = []
    if s - p["ramp_down"] > 0:
        knots += [(0.0, p["t_pre"]), (s - p["ramp_down"], p["t_pre"])]
    else:  # the ramp began before midnight: where it is at 0 h
        knots += [(0.0, p["t_pre"] + (-25.0 - p["t_pre"]) * (p["ramp_down"] - s) / p["ramp_down"])]
    knots += [(s, -25.0), (s + 8.0, -25.0), (s + 8.0 + p["ramp_up"], p["t_post"]), (24.0, p["t_post"])]
    return knots


def harsh_sets(p):
    knots = ", ".join(f"[{round(t * 60)} min, {fmt_num(v)}]" for t, v in harsh_knots(p))
    return [
        f"disturbances.T_out.knots=[{knots}]",
        f"disturbances.q_co2_extra.pulse={{start: 6 h, duration: 2 h, amplitude: {fmt_num(p['burst'])}}}",
        f"disturbances.UA_extra.pulse={{start: 14 h, duration: 10 min, amplitude: {fmt_num(p['door'])}}}",
    ]


PROBLEMS = {
    "mixed_4day": (MIXED_PARAMS, mixed_sets, MIXED_TARGETS),
    "harsh_day": (HARSH_PARAMS, harsh_sets, HARSH_TARGETS),
}


class Runner:
    """One evaluation: a run of Architecture A on the scenario @p name."""

    def __init__(self, cli, name, workdir):
        self.cli, self.name = Cli(cli, workdir, "fit_reconstruction"), name

    def metrics(self, sets, tag):
        return self.cli.metrics(SCEN / f"{self.name}.yaml", SCEN / "arc.yaml", sets, tag)


def cost_of(m, targets):
    return sum(((m[k] - t) / band(t)) ** 2 if band(t) > 0 else 0.0 for k, t, band in targets)


def report(m, targets):
    lines = [f"{'metric':<22} {'paper A':>12} {'band':>10} {'fitted':>12} {'residual':>12} {'in band':>8}"]
    for k, t, band in targets:
        r = m[k] - t
        lines.append(f"{k:<22} {t:>12.6g} {band(t):>10.4g} {m[k]:>12.6g} {r:>+12.4g} "
                     f"{'yes' if abs(r) <= band(t) else 'NO':>8}")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", choices=sorted(PROBLEMS))
    ap.add_argument("--evals", type=int, default=600, help="largest number of runs (default 600)")
    ap.add_argument("--jobs", type=int, default=2, help="runs at once (default 2)")
    ap.add_argument("--start", choices=["current", "center"], default="current",
                    help="start at the listed starting values or at the centre of the bounds")
    ap.add_argument("--check", action="store_true", help="run the scenario file as it is and report")
    ap.add_argument("--cli", default=None)
    args = ap.parse_args()

    params, to_sets, targets = PROBLEMS[args.scenario]
    with tempfile.TemporaryDirectory(prefix="arcmas-fit-") as tmp:
        run = Runner(args.cli or find_cli("fit_reconstruction"), args.scenario, tmp)
        if args.check:
            m = run.metrics([], "check")
            print(report(m, targets))
            print(f"cost {cost_of(m, targets):.4f}")
            return

        lo = [b[1] for b in params]
        hi = [b[2] for b in params]
        names = [b[0] for b in params]
        # The search runs on [0, 1] per parameter, mapped linearly onto its bounds.
        def point(x):
            return {n: lo[i] + x[i] * (hi[i] - lo[i]) for i, n in enumerate(names)}

        cache = {}
        pool = concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs))

        def evaluate(xs):
            todo = [x for x in xs if x not in cache]
            futures = {x: pool.submit(run.metrics, to_sets(point(x)), f"e{len(cache) + i}")
                       for i, x in enumerate(todo)}
            for x, f in futures.items():
                m = f.result()
                cache[x] = (cost_of(m, targets), m)
                print(f"eval {len(cache):4d} cost {cache[x][0]:10.4f}", flush=True)
            return [cache[x][0] for x in xs]

        if args.start == "current":
            x = tuple(round((b[3] - b[1]) / (b[2] - b[1]), 6) for b in params)
        else:
            x = tuple(0.5 for _ in params)
        best = evaluate([x])[0]
        x, best = compass(evaluate, x, best, 0.25, 1.0 / 128, lambda: len(cache) < args.evals)
        pool.shutdown()

        p = point(x)
        m = cache[x][1]
        print(f"\nbest cost {best:.4f} after {len(cache)} runs")
        print("parameters (value, bounds):")
        for i, n in enumerate(names):
            at = " (at a bound)" if x[i] in (0.0, 1.0) else ""
            print(f"  {n:<11} {fmt_num(p[n]):>10}   [{fmt_num(lo[i])}, {fmt_num(hi[i])}]{at}")
        print(report(m, targets))
        print("--set values:")
        for s in to_sets(p):
            print(f"  {s}")


if __name__ == "__main__":
    main()
