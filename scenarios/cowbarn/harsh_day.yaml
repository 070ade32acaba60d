# The paper's harsh-day stress test (24 h), reconstructed: the nominal day's
# events (the first day of mixed_4day.yaml) with a deep cold snap and half
# the heater. Choices (the paper gives only "ramps to -25 degC and holds 8 h
# across the CO2 burst, heater 50 kW"):
#  - T_out: -5 degC at midnight, a ramp to -25 degC by 03:00, held until
#    11:00 (8 h, across the 06:00-08:00 burst), back to -5 degC by 15:00.
#  - The door event (+5000 W/K for 10 min) at 14:00, the milking herd
#    (100 cows, 15:00-19:00), the CO2 burst (2.0e-3 m3/s, 06:00-08:00), the
#    u0 schedule and cc_1000's setpoint change as on the nominal day.
scenario: harsh_day
description: 24 h cold snap to -25 degC for 8 h across the CO2 burst, 50 kW heater.
duration: 24 h
sample_period: 2 s
operator_period: 5 min
seed: 11

solver: {method: arkode_erk, rtol: 1.0e-7, atol: 1.0e-10}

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
    knots: [[0 h, -5], [3 h, -25], [11 h, -25], [15 h, -5], [24 h, -5]]
  n_cows:
    steps: [[0 h, 80], [15 h, 100], [19 h, 80]]
  q_co2_extra:
    pulse: {start: 6 h, duration: 2 h, amplitude: 2.0e-3}
  UA_extra:
    pulse: {start: 14 h, duration: 10 min, amplitude: 5000}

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
  samples_clipped: {kind: conditioned, stage: clip}            # samples x MVs
  samples_rate_limited: {kind: conditioned, stage: rate_limit}
  # tc_5's mode every operator_period; for an agent without modes (a PI),
  # the mode a rule operator with a 1 K band would report on the measured T.
  mode_flips: {kind: mode_flips, agent: tc_5, signal: T, on: measured, ref: 5, pb: 1, constraint: lower}
