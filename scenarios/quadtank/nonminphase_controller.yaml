# nonminphase_override.yaml hard-coded in one controller, quadtank_pi:
#   v1 = clip(MIN(level_2, guard_4), 0, 10 V),  v2 = clip(MIN(level_1, guard_3), 0, 10 V)
# with the same blocks, names and tunings (see nonminphase_pi.yaml and
# nonminphase_override.yaml for how they were obtained). The validation
# swap: it must give byte-identical trajectories to nonminphase_override.yaml.
architecture: nonminphase_controller
description: P+ decentralised PI with overflow overrides, as the hard-coded quadtank_pi controller.
controller:
  plugin: quadtank_pi
  period: sample
  params:
    v1:
      loop:  {name: level_2, cv: h2, sp: sp_h2, Kc: 0.316, Ti: 124.6}
      guard: {name: guard_4, cv: h4, sp: h_guard, Kc: 1.80, Ti: 40.0}
    v2:
      loop:  {name: level_1, cv: h1, sp: sp_h1, Kc: 0.268, Ti: 85.1}
      guard: {name: guard_3, cv: h3, sp: h_guard, Kc: 1.30, Ti: 39.7}
