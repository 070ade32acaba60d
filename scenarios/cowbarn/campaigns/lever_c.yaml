# Lever C on the 4-day scenario and on Case IIB, seeds 1-8: Rule-MAS, B and
# C without it, with its hysteresis and (B and C) with its continuous
# target, beside A. B and C use the emulated LLM stand-in, as their files
# say. The table of docs/lever-c.md comes from this campaign:
#   arcmas sweep scenarios/cowbarn/campaigns/lever_c.yaml --out runs/lever_c
#   arcmas collect runs/lever_c
# Paths are relative to this file.
name: lever_c
scenarios: [../mixed_4day.yaml, ../case_iib.yaml]
architectures: [../arc.yaml, ../rule_mas.yaml, ../rule_mas_hyst.yaml,
                ../llm_mas_b.yaml, ../llm_mas_b_hyst.yaml, ../llm_mas_b_target.yaml,
                ../llm_mas_c.yaml, ../llm_mas_c_hyst.yaml, ../llm_mas_c_target.yaml]
seeds: [1, 2, 3, 4, 5, 6, 7, 8]
outputs: {level: metrics}
set:
  # The scenarios' mode_flips counts the mode tc_5 reports. This one
  # classifies the measured T itself (1 K band about 5 degC, no agent), so a
  # change that only relabels a mode does not lower it.
  - "metrics.mode_flips_T={kind: mode_flips, signal: T, on: measured, ref: 5, pb: 1, constraint: lower}"
report: [heater_kWh, mode_flips, mode_flips_T, selector_switches, hours_T_below_3p5, hours_C_above_1050,
         hours_T_below_0, iae_C]
