# Case IIB over 16 seeds with B, C and Rule-MAS, at three move-rate limits
# of the six operator agents (their rate_max, %/min; 10 is the files' own
# value). B and C use the emulated LLM stand-in as their files say, so the
# summary marks them as such. Run and summarize it with
#   arcmas sweep scenarios/cowbarn/campaigns/case_iib_seeds.yaml --out runs/case_iib_seeds
#   arcmas collect runs/case_iib_seeds
# Paths are relative to this file.
name: case_iib_seeds
scenarios: [../case_iib.yaml]
architectures: [../llm_mas_b.yaml, ../llm_mas_c.yaml, ../rule_mas.yaml]
seeds: {count: 16, campaign_seed: 2024}
# Each run writes its metrics and, for B and C, the cassette that `arcmas
# replay` checks it with, compressed: about 0.15 GB for the 144 runs,
# where the scenarios' own outputs (every file, plain) would write about
# 6 GB. To see one run's trajectory and logs, run it again with `arcmas
# run` and `--set outputs.level=full` (its run id's overrides and seed are
# in campaign.json).
outputs: {level: metrics, compression: zstd}
grid:
  # One point sets the rate_max of every agent (the same six constraints
  # in the three files).
  rate_max: [agents.*.params.rate_max=5, agents.*.params.rate_max=10, agents.*.params.rate_max=20]
report: [T_min, hours_T_below_0, hours_C_above_1000, hours_C_above_3000, heater_kWh, fan_hours]
