# Rule-MAS polled every 2 s: the team of rule_mas.yaml (see there) at the
# regulatory cadence of the PI chain.
#   alpha = clip((v + PB/2) / PB, 0, 1),  u = u_idle + alpha (u_saturate - u_idle)
#   v: the signed violation, positive on the unsafe side.
# Bands: the paper gives only cc_1000's (100 ppm). cc_3000 uses 300 ppm (a
# narrower band limit-cycles), the temperature agents 1 K.
# rate_max: not given by the paper; 10 %/min here (the plugin default).
architecture: rule_mas_2s
description: Rule-based operator agents every 2 s and the rule-based selector chain.
agents:  # priority: for `design check` only (the run ignores it); tc_0 and cc_3000 are the paper's safety overrides
  - {name: tc_5,      plugin: rule, mv: u1, period: sample,
     params: {cv: T, sp: sp_tc_5,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1,   rate_max: 10, unit: degC, mv_label: fan}, priority: comfort}
  - {name: cc_1000,   plugin: rule, mv: u1, period: sample,
     params: {cv: C, sp: sp_cc_1000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 100, rate_max: 10, unit: ppm, mv_label: fan}, priority: comfort}
  - {name: tc_20,     plugin: rule, mv: u1, period: sample,
     params: {cv: T, sp: sp_tc_20,     constraint: upper, u_idle: 0,   u_saturate: 100, pb: 1,   rate_max: 10, unit: degC, mv_label: fan}, priority: comfort}
  - {name: tc_0,      plugin: rule, mv: u1, period: sample,
     params: {cv: T, sp: sp_tc_0,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1,   rate_max: 10, unit: degC, mv_label: fan}, priority: safety}
  - {name: cc_3000,   plugin: rule, mv: u1, period: sample,
     params: {cv: C, sp: sp_cc_3000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 300, rate_max: 10, unit: ppm, mv_label: fan}, priority: safety}
  - {name: tc_heater, plugin: rule, mv: u2, period: sample,
     params: {cv: T, sp: sp_tc_heater, constraint: lower, u_idle: 0,   u_saturate: 100, pb: 1,   rate_max: 10, unit: degC, mv_label: heater}, priority: comfort}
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
