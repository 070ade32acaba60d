# The paper's harsh-day stress test (24 h), reconstructed and fitted. The
# paper says only: T_out ramps to -25 degC and is held for 8 h straddling the
# unmeasured CO2 burst, the heater is 50 kW, everything else (noise seed,
# actuator lag, operator schedule, door event) as on the nominal day.
# Fixed from the paper: the -25 degC hold of 8 h covering the 06:00-08:00
# burst, P_h = 50 kW, the milking herd (100 cows 15:00-19:00), the u0
# schedule and cc_1000's setpoint change of the nominal day, a 1 h warm-up.
# Free, bounded, and fitted by scenarios/cowbarn/tools/fit_reconstruction.py harsh_day so that
# Architecture A (arc.yaml) gives the paper's A row (229 runs; bounds in the
# script):
#   T_out before the ramp   0.0 degC     [-15, 0]   (at its bound)
#   hold start              02:54        [0, 6 h]   (ramp down 2.41 h, from 00:30)
#   hold end                10:54        (start + 8 h)
#   ramp back up            5.97 h       [1, 8 h]   (to 16:52)
#   T_out after the ramp   -6.64 degC    [-15, 0]
#   CO2 burst, 06:00-08:00  1.84e-3 m3/s [0, 4e-3]
#   door event at 14:00     0 W/K        [0, 1e4]   (at its bound: no door)
# Residuals (fitted - paper; band): IAE_C 3.3502e7 (+1.3e4; 1.67e6),
# C>1050 15.57 h (-0.32; 1.59), C>3000 0 h (0; 0.1), T<3.5 15.14 h (-0.59;
# 1.57), T<0 5.22 h (+0.06; 0.52), heater 875.4 kWh (+1.7; 43.7), fan
# 7.76 h (-0.38; 0.81), switches 368 (-1; 92). Every figure in its band.
# Strained: the door event of the nominal day fits best at zero size, and
# the burst (1.84e-3) and the levels differ from the fitted 4-day scenario's,
# where the paper says both days share them.
scenario: harsh_day
description: 24 h cold snap to -25 degC for 8 h across the CO2 burst, 50 kW heater.
duration: 24 h
warmup: 1 h               # the run starts from a closed-loop hour, not the open-loop steady state
sample_period: 2 s
operator_period: 5 min
seed: 11

solver: {method: rk4, rtol: 1.0e-7, atol: 1.0e-10}   # see "Solver" at the end

plant:
  plugin: cowbarn
  params:
    P_h: 50000            # half the nominal heater

actuators:
  u1: {lag: 20 s, initial: u0}
  u2: {lag: 20 s, initial: 0}

noise:
  C: {sigma: 15}
  T: {sigma: 0.1}

disturbances:
  T_out:
    knots: [[0 min, 0], [30 min, 0], [174 min, -25], [654 min, -25], [1012 min, -6.64062], [1440 min, -6.64062]]
  n_cows:
    steps: [[0 h, 80], [15 h, 100], [19 h, 80]]
  q_co2_extra:
    pulse: {start: 6 h, duration: 2 h, amplitude: 0.00184375}
  UA_extra:
    pulse: {start: 14 h, duration: 10 min, amplitude: 0}

schedules:
  u0:
    steps: [[0 h, 50], [3 h, 40], [8 h, 55], [10 h, 65], [21 h, 50]]
  sp_tc_5: 5
  sp_cc_1000:
    steps: [[0 h, 1000], [16 h, 1200], [19 h, 1000]]
  sp_tc_20: 20
  sp_tc_0: 0
  sp_cc_3000: 3000
  sp_tc_heater: 4

metrics:
  T_min: {kind: min, signal: T}
  hours_T_below_0: {kind: time_below, signal: T, threshold: 0}
  hours_T_below_3p5: {kind: time_below, signal: T, threshold: 3.5}
  hours_T_above_20: {kind: time_above, signal: T, threshold: 20}
  hours_C_above_1000: {kind: time_above, signal: C, threshold: 1000}
  hours_C_above_1050: {kind: time_above, signal: C, threshold: 1050}
  hours_C_above_3000: {kind: time_above, signal: C, threshold: 3000}
  C_max: {kind: max, signal: C}
  # The same on the measurements (T_meas, C_meas: the true state plus the
  # sensor noise), which some of the paper's figures sit closer to; see
  # README, "Metrics on the true state and on the measurement".
  T_min_meas: {kind: min, signal: T, on: measured}
  hours_T_below_0_meas: {kind: time_below, signal: T, threshold: 0, on: measured}
  hours_T_below_3p5_meas: {kind: time_below, signal: T, threshold: 3.5, on: measured}
  hours_T_above_20_meas: {kind: time_above, signal: T, threshold: 20, on: measured}
  hours_C_above_1000_meas: {kind: time_above, signal: C, threshold: 1000, on: measured}
  hours_C_above_1050_meas: {kind: time_above, signal: C, threshold: 1050, on: measured}
  hours_C_above_3000_meas: {kind: time_above, signal: C, threshold: 3000, on: measured}
  C_max_meas: {kind: max, signal: C, on: measured}
  iae_C: {kind: iae, signal: C, ref: 1000}
  heater_kWh: {kind: energy, signal: u2_act, power: /plant/params/P_h}
  fan_hours: {kind: mv_hours, signal: u1_act}
  # Changes of the element whose request reaches the MV (an agent, a loop
  # or the init); the conditioning stages (clip, rate_limit) are not
  # winners and are counted apart. The unsuffixed count is u1's, the
  # paper's (its chain is on u1).
  selector_switches: {kind: switches, mv: u1}
  selector_switches_u1: {kind: switches, mv: u1}
  selector_switches_u2: {kind: switches, mv: u2}
  selector_switches_effective: {kind: effective_switches, mv: u1}   # only the winners that held u1 off its bounds
  samples_clipped: {kind: conditioned, stage: clip}            # samples x MVs
  samples_rate_limited: {kind: conditioned, stage: rate_limit}
  # tc_5's mode every operator_period; for an agent without modes (a PI),
  # the mode a rule operator with a 1 K band would report on the measured T.
  mode_flips: {kind: mode_flips, agent: tc_5, signal: T, on: measured, ref: 5, pb: 1, constraint: lower}

report:                   # the columns of `arcmas compare`, as the paper's harsh-day table
  - {metric: iae_C,              header: "IAE_C",         format: .0f}
  - {metric: hours_C_above_1050, header: "C>1050 [h]",    format: .2f}
  - {metric: hours_C_above_3000, header: "C>3000 [h]",    format: .2f}
  - {metric: hours_T_below_3p5,  header: "T<3.5 [h]",     format: .2f}
  - {metric: hours_T_below_0,    header: "T<0 [h]",       format: .2f}
  - {metric: heater_kWh,         header: "Heat [kWh]",    format: .1f}
  - {metric: fan_hours,          header: "Fan-h",         format: .2f}
  - {metric: selector_switches,  header: "Switches",      format: .0f}

figures:                  # what `arcmas plot` and `arcmas compare` draw
  overlay:                # the paper's four-panel overlay, one line per run
    panels:
      - title: CO2
        signals: [C]
        ylabel: C [ppm]
        lines: [{value: 1000, label: comfort 1000 ppm}, {value: 3000, label: sick limit 3000 ppm}]
      - title: barn temperature
        signals: [T]
        ylabel: T [degC]
        regions: [{below: 0, label: freeze region (T < 0 degC)}]
      - title: fan
        signals: [u1]
        ylabel: u1 [%]
      - title: outdoor temperature
        signals: [T_out]
        ylabel: T_out [degC]

# Solver. The barn is small (2 states, 2 actuator lags) and not stiff at 2 s,
# so it is integrated by the classical fixed-step RK4, one 2 s step a sample
# (4 right-hand sides). A fixed step controls no error; `arcmas check-solver
# harsh_day.yaml arc.yaml` measures it against the adaptive ERK at rtol 1e-11,
# both driven by the same MVs: largest deviation 9.4e-6 ppm in C and 1.3e-7 K
# in T (Architecture A), four orders of magnitude inside the bound of 0.05 ppm
# / 0.005 K. rtol and atol apply when another method is chosen (--set
# solver.method=arkode_erk).
