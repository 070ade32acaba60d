# Rule-MAS (rule_mas.yaml, see there) with Lever C's hysteresis on the request:
# each comfort agent's band reads v through a play of width h (rule
# operator, `hysteresis`): its request and its reported mode move only once
# v has moved more than h, so the label never changes without the MV
# request. Everything else is rule_mas.yaml's.
# Lever C, the paper's remedy for the mode chatter it leaves to future work
# (docs/lever-c.md). Hysteresis margins, chosen before any run
# and not tuned to a result: a quarter of each agent's proportional band
# (0.25 K on the 1 K temperature bands, 25 ppm on cc_1000's 100 ppm), about
# 2.5 sigma of the T sensor's noise and 1.7 sigma of the C sensor's. Only the
# four comfort agents carry Lever C; the two safety overrides (tc_0,
# cc_3000) keep their plain law, so no margin delays a freeze or sick-cow
# action.
architecture: rule_mas_hyst
description: Rule-based operator agents and the rule-based selector chain, with Lever C (hysteresis).
agents:  # priority: for `design check` only (the run ignores it); tc_0 and cc_3000 are the paper's safety overrides
  - {name: tc_5,      plugin: rule, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_5,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1,   rate_max: 10, hysteresis: 0.25, unit: degC, mv_label: fan}, priority: comfort}
  - {name: cc_1000,   plugin: rule, mv: u1, period: operator,
     params: {cv: C, sp: sp_cc_1000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 100, rate_max: 10, hysteresis: 25, unit: ppm, mv_label: fan}, priority: comfort}
  - {name: tc_20,     plugin: rule, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_20,     constraint: upper, u_idle: 0,   u_saturate: 100, pb: 1,   rate_max: 10, hysteresis: 0.25, unit: degC, mv_label: fan}, priority: comfort}
  - {name: tc_0,      plugin: rule, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_0,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1,   rate_max: 10, unit: degC, mv_label: fan}, priority: safety}
  - {name: cc_3000,   plugin: rule, mv: u1, period: operator,
     params: {cv: C, sp: sp_cc_3000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 300, rate_max: 10, unit: ppm, mv_label: fan}, priority: safety}
  - {name: tc_heater, plugin: rule, mv: u2, period: operator,
     params: {cv: T, sp: sp_tc_heater, constraint: lower, u_idle: 0,   u_saturate: 100, pb: 1,   rate_max: 10, hysteresis: 0.25, unit: degC, mv_label: heater}, priority: comfort}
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
