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
grid:
  # One point sets all six agents' rate_max together (agents 0-5 are the
  # same six constraints, in the same order, in the three files).
  rate_max:
    - [agents.0.params.rate_max=5, agents.1.params.rate_max=5, agents.2.params.rate_max=5, agents.3.params.rate_max=5, agents.4.params.rate_max=5, agents.5.params.rate_max=5]
    - [agents.0.params.rate_max=10, agents.1.params.rate_max=10, agents.2.params.rate_max=10, agents.3.params.rate_max=10, agents.4.params.rate_max=10, agents.5.params.rate_max=10]
    - [agents.0.params.rate_max=20, agents.1.params.rate_max=20, agents.2.params.rate_max=20, agents.3.params.rate_max=20, agents.4.params.rate_max=20, agents.5.params.rate_max=20]
report: [T_min, hours_T_below_0, hours_C_above_1000, hours_C_above_3000, heater_kWh, fan_hours]
