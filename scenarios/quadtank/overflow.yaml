# A setpoint change that overflows an upper tank unless something defends
# it, at the non-minimum-phase point P+ (gamma = 0.43, 0.34, pumps at
# 3.15 V): tank 1 to 19.5 cm and tank 2 down to 9 cm at 100 s. At P+ tank 1
# is fed mostly through tank 3, so with tank 2 low the h1 loop can reach
# 19.5 cm only by filling tank 3 to about the same level; without
# overrides (nonminphase_pi.yaml) tank 3 reaches its rim at 20 cm and
# spills. The overrides (nonminphase_override.yaml, _controller, _rule,
# _llm) keep it below the 16 cm limit (they hold it at 15 cm), at the cost of tank 2's
# setpoint, which the pumps can then no longer meet.
#   arcmas run scenarios/quadtank/overflow.yaml scenarios/quadtank/nonminphase_override.yaml
scenario: overflow
description: >
  P+: setpoints to h1 = 19.5 cm and h2 = 9 cm at 100 s; upper tanks limited
  to 16 cm, rims at 20 cm.
duration: 3000 s
sample_period: 1 s
operator_period: 5 s
seed: 1

# The adaptive ERK: the rim is a kink in the model that a fixed step
# straddles. `arcmas check-solver overflow.yaml nonminphase_pi.yaml` (tank
# 3 spills): rk4 at 1 s is off by 1.5e-2 cm (h3) at the rim, rk4 with
# substeps 10 by 2.2e-4 cm, arkode_erk at these tolerances by 1.5e-6 cm
# (h1), against the ERK at rtol 1e-11 with the same pump voltages.
solver:
  method: arkode_erk
  rtol: 1.0e-7
  atol: 1.0e-10

plant:
  plugin: quadtank
  params:
    operating_point: nonminimum_phase

actuators:
  v1: {initial: 3.15}
  v2: {initial: 3.15}

disturbances: {q_d1: 0, q_d2: 0, q_d3: 0, q_d4: 0}

schedules:
  sp_h1: {steps: [[0 s, 12.44], [100 s, 19.5]]}
  sp_h2: {steps: [[0 s, 13.17], [100 s, 9.0]]}
  h_upper_max: 16         # the upper tanks' limit (they overflow at 20 cm)
  h_guard: 15             # the overrides' setpoint, 1 cm below the limit for their overshoot

metrics:
  h3_max: {kind: max, signal: h3}
  h4_max: {kind: max, signal: h4}
  hours_h3_above_limit: {kind: time_above, signal: h3, threshold: 16}
  hours_h3_at_rim: {kind: time_above, signal: h3, threshold: 19.99}
  iae_h1: {kind: iae, signal: h1, ref: sp_h1}
  iae_h2: {kind: iae, signal: h2, ref: sp_h2}
  switches_v1: {kind: switches, mv: v1}
  switches_v2: {kind: switches, mv: v2}

report:
  - {metric: h3_max,               header: "max h3 [cm]",       format: .2f}
  - {metric: hours_h3_above_limit, header: "t(h3>16) [h]",      format: .3f}
  - {metric: hours_h3_at_rim,      header: "t(h3 at rim) [h]",  format: .3f}
  - {metric: iae_h1,               header: "IAE h1 [cm s]",     format: .0f}
  - {metric: iae_h2,               header: "IAE h2 [cm s]",     format: .0f}
  - {metric: switches_v2,          header: "switches v2",       format: .0f}
