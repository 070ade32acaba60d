# Decentralised PI at P+ (pairing and tuning as in nonminphase_pi.yaml)
# with overflow overrides: per pump, a PI guard on the upper tank that pump
# fills (v1 fills tank 4, v2 tank 3), taken by a MIN selector whenever it
# asks for less than the level loop. A guard's error is h_guard - level (15 cm, 1 cm below the 16 cm limit), so
# it asks for more than the loop until its tank nears the limit; its
# integrator tracks the applied voltage in the meantime (back-calculation).
#
# Guard tuning: SIMC on the same kind of step fit, of the upper tank's
# response to its pump, tau_c = 10 s:
#   h3 <- v2: K = 3.051 cm/V, tau = 39.7 s, theta = 0: Kc = 1.30 V/cm, Ti = 39.7 s
#   h4 <- v1: K = 3.216 cm/V, tau = 58.0 s, theta = 0: Kc = 1.80 V/cm, Ti = 40.0 s
# nonminphase_controller.yaml is the same structure hard-coded
# (quadtank_pi); the two give byte-identical trajectories.
architecture: nonminphase_override
description: P+ decentralised PI with MIN-selector PI overrides on the upper tanks.
agents:  # priority: for `design check` only (the run ignores it); the overflow guards are safety overrides
  - {name: level_2, plugin: pi, mv: v1, period: sample, params: {cv: h2, sp: sp_h2, Kc: 0.316, Ti: 124.6}, priority: comfort}
  - {name: guard_4, plugin: pi, mv: v1, period: sample, params: {cv: h4, sp: h_guard, Kc: 1.80, Ti: 40.0}, priority: safety}
  - {name: level_1, plugin: pi, mv: v2, period: sample, params: {cv: h1, sp: sp_h1, Kc: 0.268, Ti: 85.1}, priority: comfort}
  - {name: guard_3, plugin: pi, mv: v2, period: sample, params: {cv: h3, sp: h_guard, Kc: 1.30, Ti: 39.7}, priority: safety}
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
