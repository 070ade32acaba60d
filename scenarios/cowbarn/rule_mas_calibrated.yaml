# Rule-MAS calibrated: the team of rule_mas.yaml (six rule agents, a
# proportional band with a slew limit, no integrator, polled at the
# scenario's operator_period, under the rule-based selector_chain) with the
# values the paper does not give fitted to its 4-day Rule-MAS row (IAE_C
# 4.21e7, C>1050 8.50 h, T<3.5 3.67 h, heater 422 kWh, 132 mode flips):
#   scenarios/cowbarn/tools/fit_rule_mas.py                       (355 evaluations)
#   scenarios/cowbarn/tools/fit_rule_mas.py --sample 0 --step 0.0625 --evals 110 \
#     --start pb_T=3.223,rate_fan=15.91,rate_heater=0.9839,offset_fan_T=0,offset_heater=0.2043,offset_C=0.2
#                                                                 (113 more, from a point near the first's end)
#   scenarios/cowbarn/tools/fit_rule_mas.py --check               (this file's row)
# One value per kind of agent, the same on every scenario:
#   pb of the temperature agents (tc_5, tc_20, tc_0, tc_heater)  3.141 K     [0.5, 4]
#   rate_max of the five fan agents                              16.85 %/min [0.5, 20]
#   rate_max of the heater agent                                 0.7813 %/min [0.5, 20]
#   band_offset of tc_5, tc_20, tc_0                             0.01562     [0, 1]
#   band_offset of tc_heater                                     0.2277      [0, 1]
#   band_offset of cc_1000 and cc_3000                           0.1688      [0, 1]
# cc_1000 keeps the paper's 100 ppm band, cc_3000 its 300 ppm (unchanged
# from rule_mas.yaml). The fit minimises the sum of the squared residuals,
# each divided by its band, of the medians over seeds 1-8 (see the tool).
# On the 4-day scenario (seeds 1-8, median) IAE_C, T<3.5, the heater and the
# flips tc_5 reports are inside the band; C>1050 (4.08 h against 8.50) and
# the flips of the fixed T classifier (187.5 against 132) are not. See
# docs/paper.md, "Rule-MAS calibrated on the 4-day row", for the row, the
# harsh-day and Case IIB predictions.
#   alpha = clip((v + f PB) / PB, 0, 1),  u = u_idle + alpha (u_saturate - u_idle)
#   v: the signed violation, positive on the unsafe side; f: band_offset, the
#   fraction of the band on the safe side of the setpoint (0.5 centres it,
#   as rule_mas.yaml does; near 0 the agents here ask u_idle at their
#   setpoint and their full request a band past it, the droop of a bare
#   proportional controller).
architecture: rule_mas_calibrated
description: Rule-based operator agents (bands, their places and slew limits fitted to the 4-day Rule-MAS row) and the rule-based selector chain.
agents:  # priority: for `design check` only (the run ignores it); tc_0 and cc_3000 are the paper's safety overrides
  - {name: tc_5,      plugin: rule, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_5,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 3.141, rate_max: 16.85,  band_offset: 0.01562, unit: degC, mv_label: fan}, priority: comfort}
  - {name: cc_1000,   plugin: rule, mv: u1, period: operator,
     params: {cv: C, sp: sp_cc_1000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 100,   rate_max: 16.85,  band_offset: 0.1688,  unit: ppm, mv_label: fan}, priority: comfort}
  - {name: tc_20,     plugin: rule, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_20,     constraint: upper, u_idle: 0,   u_saturate: 100, pb: 3.141, rate_max: 16.85,  band_offset: 0.01562, unit: degC, mv_label: fan}, priority: comfort}
  - {name: tc_0,      plugin: rule, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_0,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 3.141, rate_max: 16.85,  band_offset: 0.01562, unit: degC, mv_label: fan}, priority: safety}
  - {name: cc_3000,   plugin: rule, mv: u1, period: operator,
     params: {cv: C, sp: sp_cc_3000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 300,   rate_max: 16.85,  band_offset: 0.1688,  unit: ppm, mv_label: fan}, priority: safety}
  - {name: tc_heater, plugin: rule, mv: u2, period: operator,
     params: {cv: T, sp: sp_tc_heater, constraint: lower, u_idle: 0,   u_saturate: 100, pb: 3.141, rate_max: 0.7813, band_offset: 0.2277,  unit: degC, mv_label: heater}, priority: comfort}
orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      u1:
        - init: u0
        - min: [tc_5]
        - max: [cc_1000, tc_20]
        - min: [tc_0]
        - max: [cc_3000]
        - clip: [0, 100]
      u2:
        - direct: tc_heater
        - clip: [0, 100]
