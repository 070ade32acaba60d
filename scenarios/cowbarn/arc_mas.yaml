# The validation swap: Architecture A rebuilt as agents. Six `pi` operator
# agents (same SIMC gains as arc.yaml) and a `selector_chain` orchestrator
# whose network is declared below. It must reproduce arc.yaml bit for bit.
architecture: arc_mas
description: ARC as six PI operator agents and a declared selector chain.
agents:  # priority: for `design check` only (the run ignores it); tc_0 and cc_3000 are the paper's safety overrides
  - {name: tc_5,      plugin: pi, mv: u1, period: sample, params: {cv: T, sp: sp_tc_5,      Kc: -14.02, Ti: 334 s}, priority: comfort}
  - {name: cc_1000,   plugin: pi, mv: u1, period: sample, params: {cv: C, sp: sp_cc_1000,   Kc: -0.173, Ti: 387 s}, priority: comfort}
  - {name: tc_20,     plugin: pi, mv: u1, period: sample, params: {cv: T, sp: sp_tc_20,     Kc: -14.02, Ti: 334 s}, priority: comfort}
  - {name: tc_0,      plugin: pi, mv: u1, period: sample, params: {cv: T, sp: sp_tc_0,      Kc: -14.02, Ti: 334 s}, priority: safety}
  - {name: cc_3000,   plugin: pi, mv: u1, period: sample, params: {cv: C, sp: sp_cc_3000,   Kc: -0.173, Ti: 387 s}, priority: safety}
  - {name: tc_heater, plugin: pi, mv: u2, period: sample, params: {cv: T, sp: sp_tc_heater, Kc: 18.08,  Ti: 334 s}, priority: comfort}
orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      # lowest priority first; each stage acts on the running value
      u1:
        - init: u0                    # operator default fan
        - min: [tc_5]                 # keep warm (T >= 5)
        - max: [cc_1000, tc_20]       # fresh air (C <= 1000), not too hot (T <= 20)
        - min: [tc_0]                 # freeze protection (T >= 0)
        - max: [cc_3000]              # sick-cow protection (C <= 3000)
        - clip: [0, 100]
      u2:
        - direct: tc_heater           # split-parallel heater branch
        - clip: [0, 100]
