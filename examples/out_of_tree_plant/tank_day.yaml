scenario: tank_day
description: >
  The mixing tank over 8 h: the feed arrives at 15 degC, then 10 degC, then
  35 degC (too warm to stay below the upper limit), then 15 degC again.
duration: 8 h
sample_period: 2 s
operator_period: 60 s
seed: 3

solver:
  method: cvode_bdf
  rtol: 1.0e-8
  atol: 1.0e-10

plant:
  plugin: mixing_tank       # found in lib/arcmas/plugins of the installed prefix
  # 6 m3 of water at the 1.2 m level: its temperature has a time constant of
  # about 4.5 min at the feed's 0.022 m3/s, long beside the 60 s poll of the
  # temperature guards. (With 1 m2, about 55 s, the rule guard's banded law,
  # 1000 kW per K, overshoots from one poll to the next and cycles between
  # its slew limits across its whole band.)
  params: {area: 5.0, k_out: 0.02, q_max: 0.05, p_max: 2000000, T_feed: 15}
  initial: steady_state     # solved with the actuators at their initial values

actuators:
  valve: {lag: 10 s, initial: 50}
  power: {lag: 10 s, initial: 0}

noise:
  h: {sigma: 0.002}         # m
  T: {sigma: 0.05}          # degC

disturbances:
  T_feed:
    staircase:
      step: 2 h
      levels: [15, 10, 35, 15]

schedules:
  sp_level: 1.2             # m
  sp_warm: 25               # degC, lower limit
  sp_hot: 30                # degC, upper limit

metrics:
  h_iae: {kind: iae, signal: h, ref: 1.2}                      # m*s
  T_min: {kind: min, signal: T}
  T_max: {kind: max, signal: T}
  hours_T_below_23: {kind: time_below, signal: T, threshold: 23}
  hours_T_above_31: {kind: time_above, signal: T, threshold: 31}
  power_switches: {kind: switches, mv: power}
