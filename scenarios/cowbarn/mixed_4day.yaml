# The paper's 4-day mixed-season scenario (96 h), reconstructed. The paper
# describes the outdoor profile three ways (lows of -5, -10 and -15 degC) and
# gives no sizes for the CO2 burst or the door event, so every choice below
# is ours; each is a plain YAML value, so change it here or with --set.
# Choices:
#  - Plant: the paper's parameter table (the cowbarn defaults: 100 kW heater,
#    UA 1500 W/K, fan 0.5-15 m3/s, V 3000 m3).
#  - T_out: the bounded version of the results table: a -5 degC floor on
#    day 1 (winter), a transition on day 2, a +20 degC ceiling on day 3
#    (summer), a cool-down on day 4. Piecewise linear through the knots.
#  - Cows: 80, raised to 100 from 15:00 to 19:00 every day (milking).
#  - CO2 burst (unmeasured): 2 h, 06:00-08:00, on day 1 (cold regime) and on
#    day 3 (hot regime), 2.0e-3 m3/s of CO2 each: half of what 80 cows
#    exhale (80 x 5e-5 m3/s).
#  - Door open (unmeasured UA spike): +5000 W/K for 10 min at 14:00 on day 4.
#  - u0 every day: 50 %, 40 % at 03:00, 55 % at 08:00, 65 % at 10:00, 50 %
#    at 21:00. cc_1000's setpoint: 1000 ppm, 1200 ppm at 16:00, back at 19:00.
scenario: mixed_4day
description: 96 h mixed season (winter, transition, summer, cool-down with a door event).
duration: 96 h
sample_period: 2 s
operator_period: 5 min
seed: 11

solver: {method: arkode_erk, rtol: 1.0e-7, atol: 1.0e-10}

plant:
  plugin: cowbarn
  params:                 # the paper's parameter table (also the plugin's defaults)
    V: 3000               # m3
    n_cows: 80
    q_co2: 5.0e-5         # m3/s per cow
    Q_cow: 1000           # W per cow
    Q_min: 0.5            # m3/s
    Q_max: 15             # m3/s
    P_h: 100000           # W
    UA: 1500              # W/K
    C_out: 420            # ppm
    T_out: 5              # degC (nominal; the profile below drives it)

actuators:
  u1: {lag: 20 s, initial: u0}
  u2: {lag: 20 s, initial: 0}

noise:
  C: {sigma: 15}
  T: {sigma: 0.1}

disturbances:
  T_out:
    knots:
      - [0 h, -2]
      - [5 h, -5]         # day 1 night low: the -5 degC floor
      - [14 h, 0]
      - [24 h, -3]
      - [30 h, 2]         # day 2: transition
      - [38 h, 10]
      - [48 h, 8]
      - [54 h, 12]        # day 3: summer
      - [63 h, 20]        # the +20 degC ceiling
      - [72 h, 14]
      - [78 h, 10]        # day 4: cool-down
      - [86 h, 15]
      - [96 h, 6]
  n_cows:
    steps: [[0 h, 80], [15 h, 100], [19 h, 80]]
    repeat: 1 d
  q_co2_extra:
    sum:
      - pulse: {start: 6 h, duration: 2 h, amplitude: 2.0e-3}
      - pulse: {start: 54 h, duration: 2 h, amplitude: 2.0e-3}
  UA_extra:
    pulse: {start: 86 h, duration: 10 min, amplitude: 5000}

schedules:
  u0:
    steps: [[0 h, 50], [3 h, 40], [8 h, 55], [10 h, 65], [21 h, 50]]
    repeat: 1 d
  sp_tc_5: 5
  sp_cc_1000:
    steps: [[0 h, 1000], [16 h, 1200], [19 h, 1000]]
    repeat: 1 d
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
