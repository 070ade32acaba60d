# The quadruple tank (Johansson 2000) at its non-minimum-phase operating
# point P+: gamma = (0.43, 0.34), both pumps at 3.15 V. Levels in cm, pump
# voltages in V, inflows in cm3/s. Run it with one of the nonminphase_*
# architectures, e.g.
#   arcmas run scenarios/quadtank/nonminphase.yaml scenarios/quadtank/nonminphase_pi.yaml
# The run starts at the steady state the host solves for 3.15 V on both
# pumps: h = (12.442, 13.167, 4.730, 4.986) cm, the closed form of the
# model's equations (the paper's table: 12.6, 13.0, 4.8, 4.9 cm).
scenario: nonminphase
description: >
  P+: a +2 cm setpoint step on tank 1 at 100 s, one on tank 2 at 1600 s,
  and a 3 cm3/s extra inflow into upper tank 3 from 3100 s (the loops are
  slower here: the zero at +0.013 1/s bounds them).
duration: 4600 s
sample_period: 1 s
operator_period: 5 s
seed: 1

solver:                   # rk4, one 1 s step a sample. `arcmas check-solver nonminphase.yaml
  method: rk4             # nonminphase_override.yaml`: at most 9.2e-9 cm (h1) on any level against
                          # the adaptive ERK at rtol 1e-11 with the same pump voltages.

plant:
  plugin: quadtank
  params:
    operating_point: nonminimum_phase

actuators:                # no lag: the pumps follow their command within a sample
  v1: {initial: 3.15}
  v2: {initial: 3.15}

disturbances:
  q_d1: 0
  q_d2: 0
  q_d3: {steps: [[0 s, 0], [3100 s, 3]]}
  q_d4: 0

schedules:                # setpoints start at the initial levels (to 0.01 cm)
  sp_h1: {steps: [[0 s, 12.44], [100 s, 14.44]]}
  sp_h2: {steps: [[0 s, 13.17], [1600 s, 15.17]]}
  h_upper_max: 16         # the upper tanks' limit (they overflow at 20 cm)
  h_guard: 15             # the overrides' setpoint, 1 cm below the limit for their overshoot

metrics:
  iae_h1: {kind: iae, signal: h1, ref: sp_h1}                               # cm*s, whole run
  iae_h2: {kind: iae, signal: h2, ref: sp_h2}
  overshoot_h1: {kind: overshoot, signal: h1, ref: sp_h1, from: 100 s, to: 1600 s}
  overshoot_h2: {kind: overshoot, signal: h2, ref: sp_h2, from: 1600 s, to: 3100 s}
  settling_h1: {kind: settling_time, signal: h1, ref: sp_h1, from: 100 s, to: 1600 s, band: 0.05}
  settling_h2: {kind: settling_time, signal: h2, ref: sp_h2, from: 1600 s, to: 3100 s, band: 0.05}
  h3_max: {kind: max, signal: h3}
  h4_max: {kind: max, signal: h4}
  hours_h3_above_limit: {kind: time_above, signal: h3, threshold: 16}
  hours_h4_above_limit: {kind: time_above, signal: h4, threshold: 16}
  switches_v1: {kind: switches, mv: v1}     # changes of what reaches the pump: a loop or its guard
  switches_v2: {kind: switches, mv: v2}
  clipped: {kind: conditioned, stage: clip}

report:
  - {metric: iae_h1,        header: "IAE h1 [cm s]",   format: .1f}
  - {metric: iae_h2,        header: "IAE h2 [cm s]",   format: .1f}
  - {metric: overshoot_h1,  header: "OS h1 [%]",       format: .1f}
  - {metric: overshoot_h2,  header: "OS h2 [%]",       format: .1f}
  - {metric: settling_h1,   header: "t_s h1 [s]",      format: .0f}
  - {metric: settling_h2,   header: "t_s h2 [s]",      format: .0f}
  - {metric: h3_max,        header: "max h3 [cm]",     format: .2f}
  - {metric: h4_max,        header: "max h4 [cm]",     format: .2f}
  - {metric: switches_v1,   header: "switches v1",     format: .0f}
  - {metric: switches_v2,   header: "switches v2",     format: .0f}

figures:
  overlay:
    panels:
      - title: lower tanks
        signals: [h1, h2, sp_h1, sp_h2]
        ylabel: level [cm]
      - title: upper tanks
        signals: [h3, h4]
        ylabel: level [cm]
        lines: [{value: 16, label: limit 16 cm}]
      - title: pumps
        signals: [v1, v2]
        ylabel: voltage [V]
