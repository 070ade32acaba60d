#!/usr/bin/env python3
"""Bad input by class, run through the real CLI.

Every case must end with exit 2 and one located error line (or exit 0 where
the input is legal): no signal, no hang, no run directory left behind for a
refused input, and peak RSS under a bound. A bad file that `run` refuses
with an error located in that file, for a reason that needs no other file,
must be refused by `validate FILE` alone with the same line. Usage:
  fuzz_inputs.py ARCMAS_CLI SOURCE_DIR WORK_DIR
"""
import os
import re
import resource
import shutil
import subprocess
import sys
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
add("units", "PI Ti 0 s in the file", arch=sub(ARCH, b"Ti: 334 s}}", b"Ti: 0 s}}"))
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


def located(line):
    return bool(re.search(r"(\.yaml:\d+(:\d+)?: |^error: --set |^error: --seed|^error: )", line))


def run_cli(argv, cwd):
    """(problem, exit code, stderr lines without the stand-in's warning)."""
    argv = [a.encode("latin-1") if isinstance(a, str) else a for a in argv]

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))

    p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=cwd, preexec_fn=limit)
    try:
        _, stderr = p.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        return "hang (more than %d s)" % TIMEOUT_S, None, []
    if p.returncode < 0:
        return "killed by signal %d" % -p.returncode, None, []
    err = stderr.decode("utf-8", "replace")
    return None, p.returncode, [l for l in err.splitlines() if not l.startswith("[warning] emulated: ")]


def validate_alone(d, path, run_line):
    """A problem if `validate path` does not give the line `run` gave."""
    problem, rc, lines = run_cli([cli, "validate", path], d)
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
    problem, rc, lines = run_cli(argv, d)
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
        for path, name in ((sp, "scenario.yaml"), (ap, "arch.yaml")):
            if path.startswith(d) and lines[0].startswith("error: " + path + ":"):
                return validate_alone(d, path, lines[0])
    return None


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
