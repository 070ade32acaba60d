# P+: the level loops of nonminphase_pi.yaml (pairing and SIMC tuning there),
# with the overflow guards of nonminphase_override.yaml played by rule operators
# in the same MIN stages. Each guard polls every operator_period (5 s) and
# asks for the whole pump range (u_idle 10 V) while its upper tank is more
# than pb/2 = 1 cm below h_guard (15 cm), for nothing (u_saturate 0 V) from
# 1 cm above it (16 cm, the limit), and linearly in between; its request
# moves at most rate_max = 300 % of the 0..10 V range per minute (2.5 V a
# poll: at 100 %/min the request lags the rising level and tank 3 passes
# 16 cm in the overflow scenario). No
# integral memory (lever_b false): the band alone bounds the level.
architecture: nonminphase_rule
description: P+ decentralised PI with rule-operator overflow guards in MIN selectors.
agents:  # priority: for `design check` only (the run ignores it); the overflow guards are safety overrides
  - {name: level_2, plugin: pi, mv: v1, period: sample, params: {cv: h2, sp: sp_h2, Kc: 0.316, Ti: 124.6}, priority: comfort}
  - {name: guard_4, plugin: rule, mv: v1, period: operator,
     params: {cv: h4, sp: h_guard, constraint: upper, u_idle: 10, u_saturate: 0, pb: 2, rate_max: 300,
              lever_b: false, mv_label: pump v1}, priority: safety}
  - {name: level_1, plugin: pi, mv: v2, period: sample, params: {cv: h1, sp: sp_h1, Kc: 0.268, Ti: 85.1}, priority: comfort}
  - {name: guard_3, plugin: rule, mv: v2, period: operator,
     params: {cv: h3, sp: h_guard, constraint: upper, u_idle: 10, u_saturate: 0, pb: 2, rate_max: 300,
              lever_b: false, mv_label: pump v2}, priority: safety}
orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      v1:
        - direct: level_2
        - min: [guard_4]
        - clip: [0, 10]
      v2:
        - direct: level_1
        - min: [guard_3]
        - clip: [0, 10]
