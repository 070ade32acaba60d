scenario: blend_day
description: >
  The blending tank over 8 h. The concentrate arrives at 600 g/L, then
  weaker (450 g/L), then stronger (750 g/L), then at 600 again; from the
  fifth hour the downstream valve closes to 70 % for two hours. Held at its
  manual setting, the concentrate valve would leave the blend below its
  lower limit (115 g/L) in the weak stretch and above its upper limit
  (125 g/L) in the strong one.
duration: 8 h
sample_period: 2 s
operator_period: 60 s
seed: 1

solver:
  method: cvode_bdf
  rtol: 1.0e-8
  atol: 1.0e-10

plant:
  plugin: blend_tank        # examples/design_plant, built against the SDK
  params: {area: 2.0, k_out: 0.01, qc_max: 0.005, qw_max: 0.016, c_feed: 600}
  initial: steady_state     # solved with the actuators at their initial values

actuators:
  u_conc: {lag: 5 s, initial: 40}
  u_water: {lag: 5 s, initial: 50}

noise:
  h: {sigma: 0.002}         # m
  c: {sigma: 0.3}           # g/L

disturbances:
  c_feed:
    staircase:
      step: 2 h
      levels: [600, 450, 750, 600]
  draw:
    staircase:
      step: 1 h
      levels: [100, 100, 100, 100, 100, 70, 70, 100]

schedules:
  sp_level: 1.0             # m
  c_low: 115                # g/L, lower limit
  c_high: 125               # g/L, upper limit
  u_conc_manual: 40         # %, the concentrate valve's manual setting

metrics:
  h_iae: {kind: iae, signal: h, ref: 1.0}                     # m*s
  c_min: {kind: min, signal: c}
  c_max: {kind: max, signal: c}
  hours_c_below_114: {kind: time_below, signal: c, threshold: 114}
  hours_c_above_126: {kind: time_above, signal: c, threshold: 126}
