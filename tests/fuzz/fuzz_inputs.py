#!/usr/bin/env python3
"""Bad input by class, run through the real CLI.

Every case must end with exit 2 and one located error line (or exit 0 where
the input is legal): no signal, no hang, no run directory left behind for a
refused input, and peak RSS under a bound. A bad file that `run` refuses
with an error located in that file, for a reason that needs no other file,
must be refused by `validate FILE` alone with the same line. Usage:
  fuzz_inputs.py ARCMAS_CLI SOURCE_DIR WORK_DIR
"""
import http.server
import json
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import threading
import time

TIMEOUT_S = 60
RSS_LIMIT_KB = 512 * 1024
SHORT = ["--set", "duration=60 s"]  # legal runs stay short

cli, source, work = sys.argv[1], sys.argv[2], sys.argv[3]
scen_dir = os.path.join(source, "scenarios", "cowbarn")
SCENARIO = open(os.path.join(scen_dir, "case_iib.yaml"), "rb").read()
ARCH = open(os.path.join(scen_dir, "arc_mas.yaml"), "rb").read()
LLM_ARCH = open(os.path.join(scen_dir, "llm_mas_b.yaml"), "rb").read()
RULE_ARCH = open(os.path.join(scen_dir, "rule_mas.yaml"), "rb").read()


def sub(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


cases = []  # (class, name, expect, files {name: bytes} or None, args)


def add(cls, name, expect="bad", scenario=None, arch=None, args=(), cmd="run", short=True):
    cases.append((cls, name, expect, scenario, arch, list(args), cmd, short))


def s(old, new):
    return sub(SCENARIO, old, new)


# syntax
add("syntax", "unclosed flow sequence", scenario=s(b"duration: 74000 s", b"duration: [74000 s"))
add("syntax", "unterminated quote", scenario=s(b"scenario: case_iib", b'scenario: "case_iib'))
add("syntax", "tab indentation", scenario=s(b"    UA: 2000", b"\tUA: 2000"))
add("syntax", "bad indentation", scenario=s(b"    UA: 2000", b"      UA: 2000"))
add("syntax", "duplicate key", scenario=s(b"seed: 11", b"seed: 11\nseed: 12"))
add("syntax", "two documents", scenario=SCENARIO + b"---\na: 1\n")
add("syntax", "stray colon", scenario=s(b"seed: 11", b"seed: : 11"))
add("syntax", "unknown alias", scenario=s(b"seed: 11", b"seed: *nothing"))
add("syntax", "garbage", scenario=bytes(range(1, 32)) * 4)
add("syntax", "a leading comma", scenario=b"," + SCENARIO)  # yaml-cpp alone never ends on it
# structure
add("structure", "empty file", scenario=b"")
add("structure", "top-level list", scenario=b"- a\n- b\n")
add("structure", "top-level scalar", scenario=b"42\n")
add("structure", "plant is a list", scenario=s(b"plant:\n  plugin: cowbarn", b"plant:\n  - plugin: cowbarn"))
add("structure", "noise entry is a scalar", scenario=s(b"  T: {sigma: 0.1}", b"  T: 0.1"))
add("structure", "unknown top-level key", scenario=SCENARIO + b"extra: 1\n")
add("structure", "map as key", scenario=SCENARIO + b"? {a: 1}\n: 2\n")
add("structure", "missing duration", scenario=s(b"duration: 74000 s", b""))
add("structure", "agents as a map", arch=sub(ARCH, b"agents:", b"agents: {}\nagents_old:"))
# types
add("types", "seed a word", scenario=s(b"seed: 11", b"seed: eleven"))
add("types", "duration a bool", scenario=s(b"duration: 74000 s", b"duration: true"), short=False)
add("types", "rtol a string", scenario=s(b"  rtol: 1.0e-7", b"  rtol: small"))
add("types", "UA a list", args=["--set", "plant.params.UA=[1, 2]"])
add("types", "sigma null", scenario=s(b"  T: {sigma: 0.1}", b"  T: {sigma: ~}"))
add("types", "seed a float", args=["--set", "seed=1.5"])
# numbers
for key in ["plant.params.UA", "noise.T.sigma", "solver.rtol", "schedules.u0", "schedules.sp_tc_5",
            "plant.initial.T", "metrics.hours_T_below_0.threshold", "actuators.u2.initial"]:
    for v in [".nan", ".inf", "-.inf"]:
        add("numbers", f"{key}={v}", args=["--set", f"{key}={v}"])
add("numbers", "levels with .nan", scenario=re.sub(rb"levels: \[[^,\]]*", b"levels: [.nan", SCENARIO, count=1))
add("numbers", "50000 digits", args=["--set", "plant.params.UA=" + "9" * 50000])
add("numbers", "50000 digits in a file", scenario=s(b"seed: 11", b"seed: " + b"9" * 50000))
add("numbers", "1e999", args=["--set", "plant.params.UA=1e999"])
add("numbers", "seed 2^64", args=["--set", "seed=18446744073709551616"])
add("numbers", "seed -1", args=["--set", "seed=-1"])
add("numbers", "hex seed", expect="ok", args=["--set", "seed=0x10"])
add("numbers", "negative sigma", args=["--set", "noise.T.sigma=-1"])
# units
for v in ["2 parsecs", "2 ss", "-2 s", "0 s", "1e13 h", "1e15 s", "s", "2s2", "--2 s", ".inf s", "nan s"]:
    add("units", f"sample_period: {v}", args=["--set", f"sample_period={v}"])
add("units", "duration 1e15 s", scenario=s(b"duration: 74000 s", b"duration: 1e15 s"), short=False)
add("units", "duration 20 min", expect="ok", scenario=s(b"duration: 74000 s", b"duration: 20 min"), short=False)
# fixed-step solver keys
for v in ["0", "-1", "1.5", "3", "two"]:
    add("numbers", f"solver.substeps={v}", args=["--set", f"solver.substeps={v}"])
for v in ["3 s", "0 s", "-1 s", "7 ms"]:
    add("units", f"solver.step={v}", args=["--set", f"solver.step={v}"])
add("units", "solver.step=1 s", expect="ok", args=["--set", "solver.step=1 s"])
add("names", "unknown tableau", args=["--set", "solver.method=arkode_erk_fixed", "--set", "solver.tableau=RK99"])
add("names", "tableau with rk4", args=["--set", "solver.tableau=ARKODE_ZONNEVELD_5_3_4"])
add("names", "max_step with rk4", args=["--set", "solver.max_step=1 s"])
add("names", "substeps with cvode_bdf", args=["--set", "solver.method=cvode_bdf", "--set", "solver.substeps=2"])
# the same faults written in the file, where `validate FILE` alone must see them
for v in [b"0 s", b"-2 s", b"2 parsecs", b"1e15 s"]:
    add("units", "sample_period in the file: " + v.decode(), scenario=s(b"sample_period: 2 s", b"sample_period: " + v))
add("units", "duration -2000 s in the file", scenario=s(b"duration: 74000 s", b"duration: -2000 s"), short=False)
add("units", "operator_period 7 s in the file", scenario=s(b"operator_period: 60 s", b"operator_period: 7 s"))
add("numbers", "UA .nan in the file", scenario=s(b"    UA: 2000 ", b"    UA: .nan "))
add("numbers", "negative sigma in the file", scenario=s(b"  T: {sigma: 0.1}", b"  T: {sigma: -0.1}"))
add("names", "unknown noise signal in the file", scenario=s(b"  T: {sigma: 0.1}", b"  Tx: {sigma: 0.1}"))
add("names", "duplicate agent names in the file", arch=sub(ARCH, b"{name: tc_20, ", b"{name: tc_5,  "))
add("names", "controller and orchestrator in the file", arch=ARCH + b"controller: {plugin: cowbarn_arc}\n")
add("units", "agent period -60 s in the file", arch=sub(ARCH, b"mv: u1, period: sample, params: {cv: T, sp: sp_tc_5,",
                                                        b"mv: u1, period: -60 s,  params: {cv: T, sp: sp_tc_5,"))
# faults of an architecture that its agents' and orchestrator's create()
# find without a plant: `validate ARCH.yaml` alone must give run's line
add("names", "unknown agent in the chain in the file", arch=sub(ARCH, b"min: [tc_5]", b"min: [tc_9]"))
add("numbers", "clip [100, 0] in the file", arch=sub(ARCH, b"clip: [0, 100]", b"clip: [100, 0]"))
add("units", "PI Ti 0 s in the file", arch=sub(ARCH, b"Ti: 334 s}", b"Ti: 0 s}"))
add("names", "network starting with min in the file", arch=sub(ARCH, b"- init: u0", b"- min: [tc_20]"))
add("names", "agent of another MV in a network in the file", arch=sub(ARCH, b"- direct: tc_heater", b"- direct: tc_5"))
add("numbers", "rule u_saturate equal to u_idle in the file",
    arch=sub(RULE_ARCH, b"u_idle: 0,   u_saturate: 100, pb: 100", b"u_idle: 0,   u_saturate: 0,   pb: 100"))
add("names", "legal rule architecture", expect="ok", arch=RULE_ARCH)
add("names", "legal LLM architecture", expect="ok", arch=LLM_ARCH)
# names and references
add("names", "unknown plant plugin", args=["--set", "plant.plugin=nosuch"])
add("names", "plugin name with a slash", args=["--set", "plant.plugin=../../etc/passwd"])
add("names", "unknown agent plugin", arch=sub(ARCH, b"plugin: pi,", b"plugin: pii,") if b"plugin: pi," in ARCH else None)
add("names", "unknown cv", args=["--set", "agents.0.params.cv=Temp"])
add("names", "unknown mv", args=["--set", "agents.0.mv=u9"])
add("names", "duplicate agent names", args=["--set", "agents.1.name=" + "tc_5"])
add("names", "unknown backend", arch=LLM_ARCH, args=["--set", "agents.0.params.backend=operatr"])
add("names", "no backend of the default name", arch=LLM_ARCH,
    args=["--set", "llm_backends={other: {plugin: emulated}}"])
add("names", "unknown metric kind", args=["--set", "metrics.hours_T_below_0.kind=nosuch"])
add("names", "unknown metric signal", args=["--set", "metrics.hours_T_below_0.signal=nosuch"])
# sizes and depth
add("sizes", "nesting 300", scenario=SCENARIO + b"x: " + b"[" * 300 + b"]" * 300 + b"\n")
add("sizes", "nesting 100000", scenario=SCENARIO + b"x: " + b"[" * 100000 + b"]" * 100000 + b"\n")
bomb = b'a0: &a0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
for i in range(1, 10):
    bomb += b"a%d: &a%d [" % (i, i) + b",".join([b"*a%d" % (i - 1)] * 9) + b"]\n"
add("sizes", "billion laughs", scenario=SCENARIO + bomb)
add("sizes", "wide alias", scenario=SCENARIO + b"w: &w " + b"x" * 100000 + b"\nl: [" + b", ".join([b"*w"] * 200) + b"]\n")
add("sizes", "key of 100000 characters", scenario=SCENARIO + b"k" * 100000 + b": 1\n")
add("sizes", "list of 100000 items", scenario=SCENARIO + b"extra: [" + b",".join([b"1"] * 100000) + b"]\n")
add("sizes", "scenario name of 10000 characters", expect="ok", scenario=s(b"scenario: case_iib", b"scenario: " + b"n" * 10000))
# Under the 64 MiB input cap, refused by the count of values before yaml-cpp
# builds its tree (it took 82 s and 12.5 GB, then exit 1 without a place).
add("sizes", "flow list of 62 MB", scenario=SCENARIO + b"extra: [" + b"1," * 30_999_999 + b"1]\n")
add("sizes", "map of 4.85 M keys", scenario=SCENARIO + b"extra: {" + b"".join(
    b"".join(b"k%d: 1," % i for i in range(k, k + 10_000)) for k in range(0, 4_850_000, 10_000)) + b"k: 1}\n")
# (wall seconds, peak RSS in MB) that a case must stay within, each.
BOUNDS = {"flow list of 62 MB": (5, 1024), "map of 4.85 M keys": (5, 1024)}
# encodings
add("encodings", "0xFF in the name", scenario=s(b"scenario: case_iib", b"scenario: case\xff_iib"))
add("encodings", "invalid UTF-8 in a metric key", scenario=s(b"metrics:", b"metrics:\n  bad\xfe: {kind: time_below, signal: T, threshold: 0}"))
add("encodings", "invalid UTF-8 in a schedule key", scenario=s(b"schedules:", b"schedules:\n  u\xc0x: 1"))
add("encodings", "a surrogate", scenario=s(b"scenario: case_iib", b"scenario: case\xed\xa0\x80"))
add("encodings", "truncated sequence", scenario=s(b"scenario: case_iib", b"scenario: case\xe2\x82"))
add("encodings", "NUL byte", scenario=s(b"scenario: case_iib", b"scenario: case\x00iib"))
add("encodings", "UTF-16 with its byte order mark", expect="ok", scenario=SCENARIO.decode().encode("utf-16"))
add("encodings", "byte order mark", expect="ok", scenario=b"\xef\xbb\xbf" + SCENARIO)
add("encodings", "invalid UTF-8 in --set", args=["--set", b"scenario=x\xff".decode("latin-1")])
# CLI arguments
add("cli", "no arguments", cmd="")
add("cli", "unknown subcommand", cmd="frobnicate")
add("cli", "empty seed", args=["--seed", ""])
add("cli", "seed -1", args=["--seed", "-1"])
add("cli", "seed 2^64", args=["--seed", "18446744073709551616"])
add("cli", "seed 400 digits", args=["--seed", "7" * 400])
add("cli", "seed a word", args=["--seed", "abc"])
add("cli", "seed max", expect="ok", args=["--seed", "9223372036854775807"])
add("cli", "seed 2^64 - 1", args=["--seed", "18446744073709551615"])
add("cli", "--set without =", args=["--set", "duration"])
add("cli", "--set =x", args=["--set", "=x"])
add("cli", "--set empty segment", args=["--set", "solver..rtol=1"])
add("cli", "--set index past the end", args=["--set", "agents.99.name=x"])
add("cli", "unknown option", args=["--frobnicate"])
add("cli", "missing file", cmd="run-missing")
add("cli", "directory as a file", cmd="run-dir")
add("cli", "validate a directory", cmd="validate-dir")
# paths written into the scripts of sweep --emit-slurm (args: the --out name)
for name in ["o\nexit 3 #", "o\r", "o\x1b[2J", "o\x7f", "o\xc2\x85", "o\\x"]:
    add("paths", "--emit-slurm --out %r" % name, cmd="emit-slurm", args=[name])
for name in ["o p", "o $(touch pwned)", "o 'q' \"d\" %a %% #h {} {= 1 =} *"]:
    add("paths", "--emit-slurm --out %r" % name, expect="ok", cmd="emit-slurm", args=[name])


# Files arcmas wrote and reads back, edited by hand (class "records"): a
# member of a run's manifest or of a sweep's campaign.json of another type,
# or a run id that would leave the campaign. Every reader must refuse each
# with exit 2 and one line naming the file and the member, before it uses
# the file or writes anything.
MANIFEST_EDITS = [  # (name, edit, the text after "manifest.json" in the error line)
    ("seed a word", lambda m: m.update(seed="eleven"), ': seed: expected integer, got "eleven"'),
    ("seed negative", lambda m: m.update(seed=-1), ": seed: -1 is less than the minimum 0"),
    ("inputs a number", lambda m: m.update(inputs=5), ": inputs: expected array, got 5"),
    ("inputs[0] a string", lambda m: m.update(inputs=["x"]), ': inputs[0]: expected object, got "x"'),
    ("initial_state a list", lambda m: m.update(initial_state=[1]), ": initial_state: expected object, got [1]"),
    ("an initial state a string", lambda m: m["initial_state"].update(T="warm"),
     ': initial_state.T: expected number, got "warm"'),
    ("wall a list", lambda m: m.update(wall=[1]), ": wall: expected object, got [1]"),
    ("wall.elapsed_s a string", lambda m: m["wall"].update(elapsed_s="1"), ': wall.elapsed_s: expected number, got "1"'),
    ("status a number", lambda m: m.update(status=3), ": status: expected string, got 3"),
    ("engine a string", lambda m: m.update(engine="arcmas"), ': engine: expected object, got "arcmas"'),
    ("plugins an object", lambda m: m.update(plugins={}), ": plugins: expected array, got {}"),
    ("a plugin's sha256 a number", lambda m: m["plugins"][0].update(sha256=5), ": plugins[0].sha256: expected string, got 5"),
    ("prompts[0] a string", lambda m: m.update(prompts=["x"]), ': prompts[0]: expected object, got "x"'),
    ("overrides a string", lambda m: m.update(overrides="x"), ': overrides: expected array, got "x"'),
    ("config a list", lambda m: m.update(config=[]), ": config: expected object, got []"),
    ("resumes[0] a number", lambda m: m.update(resumes=[5]), ": resumes[0]: expected object, got 5"),
    ("stats.samples a string", lambda m: m.update(stats={"samples": "x"}), ': stats.samples: expected integer, got "x"'),
    ("a list", lambda m: [[1, 2]], ":1:1: expected a JSON object, got array"),
    ("not JSON", None, ":1:12: not JSON"),
]
PLAN_EDITS = [  # (name, edit, the text after "campaign.json", readers)
    ("runs a number", lambda p: p.update(runs=5), ": runs: expected array, got 5", ("collect", "sweep")),
    ("no runs", lambda p: p.pop("runs") and None, ": (document): missing required key 'runs'", ("collect", "sweep")),
    ("a run a string", lambda p: p["runs"].__setitem__(0, "x"), ': runs[0]: expected object, got "x"', ("collect", "sweep")),
    ("a seed a word", lambda p: p["runs"][0].update(seed="x"), ': runs[0].seed: expected integer, got "x"', ("collect", "sweep")),
    ("an id a number", lambda p: p["runs"][0].update(id=5), ": runs[0].id: expected string, got 5", ("collect", "sweep")),
    ("an id ../x", lambda p: p["runs"][0].update(id="../x"), ': runs[0].id: expected a run id', ("collect", "sweep")),
    ("an id ..", lambda p: p["runs"][0].update(id=".."), ': runs[0].id: expected a run id', ("collect", "sweep")),
    ("an absolute id", lambda p: p["runs"][0].update(id="/tmp/x"), ': runs[0].id: expected a run id', ("collect", "sweep")),
    ("an id with a separator", lambda p: p["runs"][0].update(id="a/b"), ': runs[0].id: expected a run id', ("collect", "sweep")),
    ("an id with a newline", lambda p: p["runs"][0].update(id="a\nb"), ': runs[0].id: expected a run id', ("collect", "sweep")),
    ("an id with a control character", lambda p: p["runs"][0].update(id="a\x01b"), ': runs[0].id: expected a run id',
     ("collect", "sweep")),
    ("a dir outside", lambda p: p["runs"][0].update(dir="../x"), ': runs[0].dir: expected "runs/', ("collect",)),
    ("grid a number", lambda p: p.update(grid=5), ": grid: expected array, got 5", ("collect", "sweep")),
    ("report[0] a number", lambda p: p.update(report=[5]), ": report[0]: expected string, got 5", ("collect", "sweep")),
    ("seeds a list", lambda p: p.update(seeds=[1]), ": seeds: expected object, got [1]", ("collect", "sweep")),
    ("a list", lambda p: [[1, 2]], ":1:1: expected a JSON object, got array", ("collect", "sweep")),
    ("not JSON", None, ":1:12: not JSON", ("collect", "sweep")),
]


def edited_json(path, edit):
    """@p edit applied to the JSON in @p path: in place, or the one value of
    the list it returns in place of the whole; None: a text cut short."""
    import json
    if edit is None:
        open(path, "wb").write(b"{\"status\": ")
        return
    data = json.load(open(path))
    out = edit(data)
    json.dump(out[0] if isinstance(out, list) else data, open(path, "w"))


def one_line_naming(argv, cwd, prefix):
    """A problem unless argv ends in exit 2 and one line starting with prefix."""
    problem, rc, lines = run_cli(argv, cwd)
    if problem:
        return problem
    if rc != 2 or len(lines) != 1 or not lines[0].startswith(prefix):
        return "exit %s, %s; expected exit 2 and one line %r" % (rc, [l[:200] for l in lines[:2]], prefix[-80:])
    return None


def record_failures(per_class):
    """Every reader of a manifest and of campaign.json, on each edit."""
    cls = "records"
    d = os.path.join(work, "records")
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    good = os.path.join(d, "good")
    campaign = os.path.join(d, "campaign.yaml")
    open(campaign, "w").write("name: small\nscenarios: [%s]\narchitectures: [%s]\nseeds: [1, 2]\nset: [duration=60]\n"
                              % (os.path.join(scen_dir, "case_iib.yaml"), os.path.join(scen_dir, "arc_mas.yaml")))
    sweep = os.path.join(d, "sweep")
    for argv in ([cli, "-q", "run", os.path.join(scen_dir, "case_iib.yaml"), os.path.join(scen_dir, "arc_mas.yaml"),
                  "--out", good] + SHORT, [cli, "-q", "sweep", campaign, "--out", sweep, "-j", "1"]):
        problem, rc, lines = run_cli(argv, d)
        if problem or rc != 0:
            return ["%s / setup: %s exit %s %s" % (cls, problem, rc, lines[:2])]
    import json
    first_id = json.load(open(os.path.join(sweep, "campaign.json")))["runs"][0]["id"]
    failures = []

    def count(name, problem):
        total, passed = per_class.get(cls, (0, 0))
        per_class[cls] = (total + 1, passed + (problem is None))
        if problem:
            failures.append("%s / %s: %s" % (cls, name, problem))

    for i, (name, edit, what) in enumerate(MANIFEST_EDITS):
        run = os.path.join(d, "m%02d" % i)
        shutil.copytree(good, run)
        # As a killed run leaves it, so that resume would take it up.
        os.remove(os.path.join(run, "metrics.json"))
        edited_json(os.path.join(run, "manifest.json"), lambda m: m.update(status="running"))
        edited_json(os.path.join(run, "manifest.json"), edit)
        before = open(os.path.join(run, "manifest.json"), "rb").read()
        prefix = "error: " + os.path.join(run, "manifest.json") + what
        for reader in (["replay", run, "--out", run + "-replay"], ["resume", run], ["diff", run, good],
                       ["diff", good, run], ["plot", run, "-o", run + "-fig"]):
            problem = one_line_naming([cli, "-q"] + reader, d, prefix)
            for left in (run + "-replay", run + "-fig"):
                if not problem and os.path.exists(left):
                    problem = "left " + left
            if not problem and open(os.path.join(run, "manifest.json"), "rb").read() != before:
                problem = "the manifest was rewritten"
            count("%s: %s" % (reader[0], name), problem)
        swept = os.path.join(d, "s%02d" % i)
        shutil.copytree(sweep, swept)
        manifest = os.path.join(swept, "runs", first_id, "manifest.json")
        edited_json(manifest, edit)
        for reader in (["collect", swept], ["sweep", campaign, "--out", swept, "-j", "1"]):
            count("%s: run manifest %s" % (reader[0], name),
                  one_line_naming([cli, "-q"] + reader, d, "error: " + manifest + what))
    for i, (name, edit, what, readers) in enumerate(PLAN_EDITS):
        swept = os.path.join(d, "p%02d" % i)
        shutil.copytree(sweep, swept)
        plan = os.path.join(swept, "campaign.json")
        edited_json(plan, edit)
        for reader in readers:
            argv = ["collect", swept] if reader == "collect" else ["sweep", campaign, "--out", swept, "-j", "1"]
            problem = one_line_naming([cli, "-q"] + argv, d, "error: " + plan + what)
            if not problem and os.path.exists(os.path.join(swept, "runs.csv")):
                problem = "runs.csv written"
            count("%s: campaign.json %s" % (reader, name), problem)
    return failures


def located(line):
    return bool(re.search(r"(\.yaml:\d+(:\d+)?: |^error: --set |^error: --seed|^error: )", line))


def run_cli(argv, cwd, bounds=None, env=None):
    """(problem, exit code, stderr lines without the stand-in's warning).
    With bounds (seconds, MB), a run longer or larger than them is a problem."""
    argv = [a.encode("latin-1") if isinstance(a, str) else a for a in argv]

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))

    # The child is reaped here (wait4), for its own peak RSS; stderr goes to
    # a file, so that no pipe needs reading meanwhile.
    with tempfile.TemporaryFile() as err_file:
        start = time.monotonic()
        p = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=err_file, cwd=cwd, preexec_fn=limit, env=env)
        while True:
            pid, status, usage = os.wait4(p.pid, os.WNOHANG)
            if pid:
                break
            if time.monotonic() - start > TIMEOUT_S:
                p.kill()
                os.wait4(p.pid, 0)
                p.returncode = -9
                return "hang (more than %d s)" % TIMEOUT_S, None, []
            time.sleep(0.005)
        wall = time.monotonic() - start
        p.returncode = os.waitstatus_to_exitcode(status)
        err_file.seek(0)
        err = err_file.read().decode("utf-8", "replace")
    if p.returncode < 0:
        return "killed by signal %d" % -p.returncode, None, []
    if bounds and (wall > bounds[0] or usage.ru_maxrss > bounds[1] * 1024):
        return "took %.1f s and %d MB; the bound is %d s and %d MB" % (
            wall, usage.ru_maxrss // 1024, bounds[0], bounds[1]), None, []
    return None, p.returncode, [l for l in err.splitlines() if not l.startswith("[warning] emulated: ")]


def validate_alone(d, path, run_line, bounds=None):
    """A problem if `validate path` does not give the line `run` gave."""
    problem, rc, lines = run_cli([cli, "validate", path], d, bounds)
    if problem:
        return "validate alone: " + problem
    # Alone, a file that is neither (an empty or a garbled one) is refused as
    # such: `run` knew its role from its place on the command line.
    if rc == 2 and len(lines) == 1 and located(lines[0]) and "not a scenario or an architecture" in lines[0]:
        return None
    if rc != 2 or lines != [run_line]:
        return "validate alone gave exit %s, %s; run gave %s" % (rc, lines[:2], run_line[:200])
    return None


def run_case(i, case):
    cls, name, expect, scenario, arch, args, cmd, short = case
    d = os.path.join(work, "case%03d" % i)
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    sp = os.path.join(scen_dir, "case_iib.yaml")
    ap = os.path.join(scen_dir, "arc_mas.yaml")
    if scenario is not None:
        sp = os.path.join(d, "scenario.yaml")
        open(sp, "wb").write(scenario)
    if arch is not None:
        ap = os.path.join(d, "arch.yaml")
        open(ap, "wb").write(arch)
        if arch is LLM_ARCH:
            shutil.copytree(os.path.join(scen_dir, "prompts"), os.path.join(d, "prompts"))
    out = os.path.join(d, "run")
    if cmd == "run":
        argv = [cli, "-q", "run", sp, ap, "--out", out] + (SHORT if short else []) + args
    elif cmd == "run-missing":
        argv = [cli, "run", os.path.join(d, "nosuch.yaml"), ap, "--out", out]
    elif cmd == "run-dir":
        argv = [cli, "run", d, ap, "--out", out]
    elif cmd == "validate-dir":
        argv = [cli, "validate", d]
    elif cmd == "emit-slurm":
        campaign = os.path.join(d, "campaign.yaml")
        open(campaign, "w").write("name: c\nscenarios: [%s]\narchitectures: [%s]\nseeds: [1]\n" % (sp, ap))
        out = os.path.join(d.encode(), args[0].encode("latin-1"))  # the bytes given
        argv = [cli, "sweep", campaign, "--out", out, "--emit-slurm"]
    else:
        argv = [cli] + ([cmd] if cmd else [])
    problem, rc, lines = run_cli(argv, d, BOUNDS.get(name))
    if problem:
        return problem
    err = "\n".join(lines)
    if expect == "ok":
        if rc != 0:
            return "exit %d, expected 0: %s" % (rc, err.strip()[:300])
        if cmd == "emit-slurm":
            scripts = [os.path.join(out, b"slurm", f) for f in (b"sweep.sbatch", b"parallel.sh")]
            for script, shell in zip(scripts, ["bash", "sh"]):
                if subprocess.run([shell, "-n", script]).returncode != 0:
                    return "%s -n %s failed" % (shell, script)
            if os.path.exists(os.path.join(d, "pwned")):
                return "a command in --out ran"
        if cmd == "run" and not args:
            for path in [p for p in (sp, ap) if p.startswith(d)]:
                problem, rc, lines = run_cli([cli, "validate", path], d)
                if problem or rc != 0:
                    return "validate alone of a legal file: %s exit %s %s" % (problem, rc, lines[:2])
        return None
    if rc != 2:
        return "exit %d, expected 2: %s" % (rc, err.strip()[:300])
    if len(lines) != 1:
        return "%d error lines, expected 1: %s" % (len(lines), err[:300])
    if not located(lines[0]):
        return "unlocated: " + lines[0][:300]
    if os.path.exists(out):
        return "a run directory was left for a refused input"
    # A mutated file refused by `run` for what it holds is refused alone.
    if cmd == "run" and not args:
        for path in (sp, ap):
            if path.startswith(d) and lines[0].startswith("error: " + path + ":"):
                return validate_alone(d, path, lines[0], BOUNDS.get(name))
    return None


# Deep JSON: every file the project writes and reads back, and the LLM's
# answers. 100 000 nested arrays in a member of a manifest, a cassette line,
# campaign.json or an agent record are refused by each reader with one line
# naming the file and exit 2; an answer 70 000 levels deep is a fall-through
# and the run goes on. (They crashed with SIGSEGV, were read past, or ended
# plot with a Python traceback.)
DEEP = b"[" * 100_000 + b"]" * 100_000


def with_deep_member(text):
    """The JSON object `text` (bytes) with a member 100 000 levels deep."""
    text = text.rstrip()
    assert text.endswith(b"}"), text[-20:]
    return text[:-1] + b',"junk":' + DEEP + b"}\n"


def deepen_line(path, number):
    lines = open(path, "rb").read().splitlines(True)
    lines[number - 1] = with_deep_member(lines[number - 1])
    open(path, "wb").write(b"".join(lines))


class DeepAnswers(http.server.BaseHTTPRequestHandler):
    """A stand-in LLM server whose every answer is 70 000 levels deep (140 KB,
    under max_response_bytes): the Anthropic body itself, or the text of an
    OpenAI-compatible answer."""

    def do_POST(self):
        self.rfile.read(int(self.headers.get("Content-Length", 0)))
        deep = "[" * 70_000 + "]" * 70_000
        if self.path.endswith("/messages"):
            body = '{"type":"message","content":[{"type":"tool_use","name":"operator_output","input":%s}]}' % deep
        else:
            body = json.dumps({"choices": [{"message": {"role": "assistant", "content": '{"mode": %s}' % deep}}]})
        data = body.encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(data)))
        self.end_headers()
        self.wfile.write(data)

    def log_message(self, *args):
        pass


def refused_deep(d, argv, file, line=None):
    """A problem unless argv exits 2 with one line naming `file` (and `line`)
    as nested too deep."""
    problem, rc, lines = run_cli(argv, d)
    if problem:
        return problem
    if rc != 2 or len(lines) != 1:
        return "exit %s, %d lines, expected exit 2 and one line: %s" % (rc, len(lines), "\n".join(lines)[:300])
    where = "error: %s:%s" % (file, "%d:" % line if line else "")
    if not lines[0].startswith(where) and ("cassette: %s:" % file) not in lines[0]:
        return "not located in %s: %s" % (file, lines[0][:300])
    if "nested deeper than 512 levels" not in lines[0]:
        return "not refused for its depth: " + lines[0][:300]
    return None


def deep_json_problems():
    """(case name, problem or None) for each reader of JSON."""
    base = os.path.join(work, "deep-json")
    shutil.rmtree(base, ignore_errors=True)
    os.makedirs(base)
    scen = os.path.join(scen_dir, "case_iib.yaml")
    arch = lambda name: os.path.join(scen_dir, name + ".yaml")

    def run(out, architecture, *extra, env=None):
        problem, rc, lines = run_cli([cli, "-q", "run", scen, arch(architecture), "--out", out,
                                      "--set", "duration=120 s", *extra], base, env=env)
        return problem or (None if rc == 0 else "exit %d: %s" % (rc, "\n".join(lines)[:300]))

    def copy(src, name):
        dst = os.path.join(base, name)
        shutil.copytree(src, dst)
        return dst

    plain, llm = os.path.join(base, "plain"), os.path.join(base, "llm")
    for out, architecture in ((plain, "arc"), (llm, "llm_mas_b")):
        problem = run(out, architecture)
        if problem:
            yield "a run to make deep", problem
            return
    plan = os.path.join(base, "campaign.yaml")
    open(plan, "w").write("name: deep\nscenarios: [%s]\narchitectures: [%s]\nseeds: [1]\nset: [duration=60]\n"
                          % (scen, arch("arc")))
    sweep_dir = os.path.join(base, "sweep")
    sweep = [cli, "-q", "sweep", plan, "--out", sweep_dir, "-j", "1"]
    problem, rc, _ = run_cli(sweep, base)
    if problem or rc != 0:
        yield "a sweep to make deep", problem or "exit %d" % rc
        return

    killed = copy(plain, "manifest")
    manifest = os.path.join(killed, "manifest.json")
    m = json.load(open(manifest))
    m["status"] = "running"
    open(manifest, "wb").write(with_deep_member(json.dumps(m, indent=2).encode()))
    before = open(manifest, "rb").read()
    problem = refused_deep(base, [cli, "resume", killed], manifest)
    if not problem and open(manifest, "rb").read() != before:
        problem = "resume rewrote the manifest"
    yield "manifest: resume", problem
    yield "manifest: replay", refused_deep(base, [cli, "replay", killed, "--out", os.path.join(base, "x")], manifest)
    yield "manifest: diff", refused_deep(base, [cli, "diff", plain, killed], manifest)
    yield "manifest: plot", refused_deep(base, [cli, "plot", killed, "-o", os.path.join(base, "figs")], manifest)

    logs = copy(llm, "agent-log")
    log = os.path.join(logs, "agents", "tc_5.jsonl")
    deepen_line(log, 2)
    yield "agent record: plot", refused_deep(base, [cli, "plot", logs, "-o", os.path.join(base, "figs")], log, 2)

    recorded = copy(llm, "cassette")
    cassette = os.path.join(recorded, "llm", "calls.jsonl")
    deepen_line(cassette, 3)
    yield "cassette: replay", refused_deep(base, [cli, "replay", recorded, "--out", os.path.join(base, "y")],
                                           cassette, 3)
    yield "cassette: the replay backend", refused_deep(
        base, [cli, "-q", "run", scen, arch("llm_mas_b"), "--out", os.path.join(base, "z"), "--set",
               "llm_backends.operator={plugin: replay, cassette: '%s'}" % cassette], cassette, 3)

    plan_json = os.path.join(sweep_dir, "campaign.json")
    deep_plan = with_deep_member(open(plan_json, "rb").read())
    open(plan_json, "wb").write(deep_plan)
    yield "campaign.json: collect", refused_deep(base, [cli, "collect", sweep_dir], plan_json)
    yield "campaign.json: a second sweep", refused_deep(base, sweep, plan_json)

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), DeepAnswers)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    url = "http://127.0.0.1:%d/v1" % server.server_address[1]
    env = dict(os.environ, ARCMAS_FUZZ_KEY="not-a-secret")
    try:
        for name, architecture, backend, flow in (
                ("answers: anthropic, to the operators", "llm_mas_b", "operator",
                 "{plugin: anthropic, base_url: '%s', model: m, retries: 0, api_key_env: ARCMAS_FUZZ_KEY}" % url),
                ("answers: openai_compat, to the operators", "llm_mas_b", "operator",
                 "{plugin: openai_compat, base_url: '%s', model: m, retries: 0}" % url),
                ("answers: openai_compat, to the supervisor", "llm_mas_c", "supervisor",
                 "{plugin: openai_compat, base_url: '%s', model: m, retries: 0}" % url)):
            out = os.path.join(base, name.split(":")[1].strip().replace(", ", "-").replace(" ", "-"))
            problem = run(out, architecture, "--set", "duration=1200 s", "--set",
                          "llm_backends.%s=%s" % (backend, flow), env=env)
            if not problem:
                metrics = json.load(open(os.path.join(out, "metrics.json")))
                if backend == "operator":
                    polls, falls = metrics["llm_polls"], metrics["fallthroughs_malformed_json"]
                    if polls == 0 or falls != polls or metrics["fallthroughs"] != polls:
                        problem = "%s polls, %s malformed_json fall-throughs: %s" % (polls, falls, metrics)
                elif metrics["supervisor_ticks"] == 0 or metrics["supervisor_accepted"] != 0:
                    problem = "a deep supervisor answer accepted: %s" % metrics
            yield name, problem
    finally:
        server.shutdown()


def main():
    os.makedirs(work, exist_ok=True)
    start = time.monotonic()
    per_class = {}
    failures = []
    for i, case in enumerate(cases):
        if case[3] is None and case[4] is None and case[0] == "names" and not case[5]:
            continue  # a mutation that did not apply to this architecture
        problem = run_case(i, case)
        total, passed = per_class.get(case[0], (0, 0))
        per_class[case[0]] = (total + 1, passed + (problem is None))
        if problem:
            failures.append("%s / %s: %s" % (case[0], case[1], problem))
    failures += record_failures(per_class)
    for name, problem in deep_json_problems():
        total, passed = per_class.get("deep json", (0, 0))
        per_class["deep json"] = (total + 1, passed + (problem is None))
        if problem:
            failures.append("deep json / %s: %s" % (name, problem))
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    for cls, (total, passed) in per_class.items():
        print("%-10s %3d cases, %3d passed" % (cls, total, passed))
    print("peak RSS of any case: %d MB" % (usage.ru_maxrss // 1024))
    print("%.1f s" % (time.monotonic() - start))
    if usage.ru_maxrss > RSS_LIMIT_KB:
        failures.append("peak RSS %d MB is over the bound of %d MB" % (usage.ru_maxrss // 1024, RSS_LIMIT_KB // 1024))
    for f in failures:
        print("FAIL " + f)
    if not failures:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if failures else 0


sys.exit(main())
