# Rule-MAS for the blending tank: the three roles of blend_pi.yaml as rule
# agents (a proportional band with a slew limit and Lever B's integral
# memory) under the same selector chain, polled at the scenario's operator
# period (60 s).
#   alpha = clip((v + PB/2) / PB, 0, 1),  u = u_idle + alpha (u_saturate - u_idle)
#   v: the signed violation, positive on the unsafe side.
# Lever B's Ti is twice the pair's tau from `arcmas design tune` (400 s for
# u_water -> h, 200 s for u_conc -> c). Bands: 0.5 m on the level; 40 g/L on
# c, so that a full swing of the valve across the band (100 % / 40 g/L =
# 2.5 %/(g/L)) stays within a few times the SIMC gain (0.694 %/(g/L)).
# Tighter settings swing c far out of its band at the 60 s poll: on
# blend_day (seeds 1-2) the lowest c falls to 81 g/L with Ti = tau, 54 and
# 47 g/L with 20 and 10 g/L bands, 65 g/L with a 0.2 m level band, against
# 106 g/L here.
# rate_max: 10 %/min (the plugin default).
architecture: blend_rule
description: Rule agents for the blending tank's level and concentration band, under the selector chain.
agents:
  - {name: level, plugin: rule, mv: u_water, period: operator,
     params: {cv: h, sp: sp_level, constraint: lower, u_idle: 0, u_saturate: 100, pb: 0.5,
              lever_b: true, Ti: 800 s, rate_max: 10, mv_label: water valve}, priority: comfort}
  - {name: c_lo,  plugin: rule, mv: u_conc, period: operator,
     params: {cv: c, sp: c_low, constraint: lower, u_idle: 0, u_saturate: 100, pb: 40,
              lever_b: true, Ti: 400 s, rate_max: 10, mv_label: concentrate valve}, priority: comfort}
  - {name: c_hi,  plugin: rule, mv: u_conc, period: operator,
     params: {cv: c, sp: c_high, constraint: upper, u_idle: 100, u_saturate: 0, pb: 40,
              lever_b: true, Ti: 400 s, rate_max: 10, mv_label: concentrate valve}, priority: comfort}
orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      u_water:
        - direct: level
        - clip: [0, 100]
      u_conc:
        - init: u_conc_manual
        - max: [c_lo]
        - min: [c_hi]
        - clip: [0, 100]
