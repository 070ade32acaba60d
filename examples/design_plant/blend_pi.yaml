# The validation swap of the blending tank: PI operator agents under a
# declared selector chain. Pairing and gains from `arcmas design analyse`
# on blend_day.yaml (see docs/design-walkthrough.md):
#   RGA diagonal 0.8 for u_water -> h and u_conc -> c (0.2 the other way);
#   u_conc -> c:  Kp 2.4 g/L/%, tau 200 s, theta 5 s (the valve's lag),
#                 paper rule tau_c + theta = 0.6 tau: Kc 0.694 %/(g/L), Ti 200 s;
#   u_water -> h: Kp 0.032 m/%, tau 400 s, theta 5 s: Kc 52.1 %/m, Ti 400 s.
# The two guards on c share the u_conc pair's tuning.
architecture: blend_pi
description: PI agents for the blending tank's level and its concentration band, under the selector chain.
agents:
  - {name: level,  plugin: pi, mv: u_water, period: sample,
     params: {cv: h, sp: sp_level, Kc: 52.1,  Ti: 400 s}, priority: comfort}     # Kc in % per m
  - {name: c_lo,   plugin: pi, mv: u_conc,  period: sample,
     params: {cv: c, sp: c_low,    Kc: 0.694, Ti: 200 s}, priority: comfort}     # Kc in % per g/L
  - {name: c_hi,   plugin: pi, mv: u_conc,  period: sample,
     params: {cv: c, sp: c_high,   Kc: 0.694, Ti: 200 s}, priority: comfort}
orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      u_water:
        - direct: level
        - clip: [0, 100]
      u_conc:
        - init: u_conc_manual   # the valve's manual setting, which the guards override
        - max: [c_lo]           # more concentrate when c falls to 115 g/L
        - min: [c_hi]           # less when it climbs to 125 g/L
        - clip: [0, 100]
