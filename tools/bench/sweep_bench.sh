#!/usr/bin/env bash
# Benchmark of `arcmas sweep` and `arcmas collect` (prints figures; not a test):
#  1. 64 Case IIB runs of Architecture A, the trajectory decimated
#     (record_period = the duration, so no run needs its writer thread):
#     wall time with --jobs 1 and --jobs 2, the speed-up, and the sweep's
#     per-run overhead against the same 64 runs as a plain shell loop of
#     `arcmas run`, measured in the same session;
#  2. 1000 short runs (duration 600 s) with --jobs 2, then `arcmas collect`.
# usage: tools/bench/sweep_bench.sh [ARCMAS]   (default build/release/bin/arcmas)
set -euo pipefail
echo "load average before: $(cut -d" " -f1-3 /proc/loadavg) (the figures mean little on a busy machine)"
root=$(cd "$(dirname "$0")/../.." && pwd)
arcmas=$(realpath "${1:-$root/build/release/bin/arcmas}")
work=$(mktemp -d /tmp/arcmas-sweep-bench-XXXXXX)
trap 'rm -rf "$work"' EXIT
scen=$root/scenarios/cowbarn/case_iib.yaml
arch=$root/scenarios/cowbarn/arc.yaml

now() { date +%s.%N; }
seconds() { python3 -c "print(f'{$2 - $1:.2f}')"; }

cat > "$work/a64.yaml" <<YAML
name: bench_a64
scenarios: [$scen]
architectures: [$arch]
seeds: [$(seq -s, 1 64)]
set: ["record_period=74000 s"]
YAML
cat > "$work/short1000.yaml" <<YAML
name: bench_short1000
scenarios: [$scen]
architectures: [$arch]
seeds: {count: 1000, campaign_seed: 1}
set: [duration=600, "record_period=600 s"]
YAML

t0=$(now); "$arcmas" -q run "$scen" "$arch" --seed 1 --set 'record_period=74000 s' --out "$work/warm" --force >/dev/null; t1=$(now)
echo "one run (warm-up): $(seconds "$t0" "$t1") s"

t0=$(now)
for s in $(seq 1 64); do
  "$arcmas" -q run "$scen" "$arch" --seed "$s" --set 'record_period=74000 s' --out "$work/loop/$s" --force >/dev/null
done
t1=$(now); loop=$(seconds "$t0" "$t1")
t0=$(now); "$arcmas" -q sweep "$work/a64.yaml" --out "$work/j1" --jobs 1 >/dev/null; t1=$(now); j1=$(seconds "$t0" "$t1")
t0=$(now); "$arcmas" -q sweep "$work/a64.yaml" --out "$work/j2" --jobs 2 >/dev/null; t1=$(now); j2=$(seconds "$t0" "$t1")
# The same metrics either way.
for s in 1 64; do
  id=$(python3 -c "import json,sys; p=json.load(open('$work/j1/campaign.json')); print(p['runs'][$s-1]['id'])")
  cmp -s "$work/loop/$s/metrics.json" "$work/j1/runs/$id/metrics.json" || { echo "seed $s: metrics differ" >&2; exit 1; }
done
python3 - "$loop" "$j1" "$j2" <<'PY'
import sys
loop, j1, j2 = map(float, sys.argv[1:])
per_run = loop / 64
print(f"64 Case IIB runs of A, record_period = duration")
print(f"  shell loop of arcmas run : {loop:7.2f} s  ({per_run * 1000:.0f} ms per run)")
print(f"  sweep --jobs 1           : {j1:7.2f} s  (overhead {(j1 - loop) / 64 * 1000:+.1f} ms per run, "
      f"{(j1 - loop) / loop * 100:+.1f} % of a run)")
print(f"  sweep --jobs 2           : {j2:7.2f} s  (speed-up over --jobs 1: {j1 / j2:.2f})")
PY

t0=$(now); "$arcmas" -q sweep "$work/short1000.yaml" --out "$work/s1000" --jobs 2 >/dev/null; t1=$(now)
echo "1000 short runs (duration 600 s), --jobs 2: $(seconds "$t0" "$t1") s"
t0=$(now); "$arcmas" -q collect "$work/s1000" >/dev/null; t1=$(now)
echo "collect of the 1000 runs: $(seconds "$t0" "$t1") s ($(($(wc -l < "$work/s1000/runs.csv") - 1)) rows in runs.csv)"
