# Rule-MAS under the smart orchestrator: rule_mas.yaml's six rule-based
# operator agents, unchanged, with smart_chain in place of selector_chain.
# smart_chain evaluates the same network through the same code and adds
# dwell, trend anticipation and the freeze guard (see
# plugins/orchestrator/smart_chain/README.md for the rules and units).
#
# Knobs: dwell and both trend gains start at 0 (off). With no supervisor, as
# here, they stay there and this architecture runs byte for byte as
# rule_mas.yaml (the zero-knob swap, tests/test_e2e_smart_chain.cpp). The
# supervisory tier that retunes them every supervisory period is declared
# under a `supervisor` key, which this file does not have yet.
# A supervisor's updates are bounded to dwell in [10, 600] s and each gain
# in [0, 500] s. The paper's architecture descriptions also name a "memory"
# parameter; its supervisor prompt and output schema carry only the dwell
# and the two trend gains, and smart_chain follows those.
#
# Our choices, not the paper's (fixed before any run of Architecture C):
#   trend window 5 min: the least-squares rate of a 0.1 K / 15 ppm noisy
#     measurement over 151 samples has a noise (one sigma) of about
#     0.006 K/min and 0.8 ppm/min; the rate deadbands, 0.02 K/min and
#     3 ppm/min, are about 3.5 of those sigmas, so noise alone rarely
#     pushes;
#   bands = each agent's proportional band (1 K, 100 ppm, 300 ppm), so a
#     gain k [s] pushes a proposal by what the agent's own band would give
#     for the CV change predicted k seconds ahead;
#   max_bias 20 % of the fan; takeover margin 10 % (a raw winner more than
#     10 % beyond the held proposal takes the stage at once); hold band 5 %
#     (when no member of a stage binds, the holder keeps it while its
#     proposal is less than 5 % on the wrong side of the stage's input; the
#     rule agents' proposals carry about 10 % of noise from 0.1 K on a 1 K
#     band). Without a band, dwell would act only where two agents share a
#     stage (max: [cc_1000, tc_20]).
architecture: smart_mas_rule
description: Rule-based operator agents and the smart orchestrator (knobs off, no supervisor).
agents:
  - {name: tc_5,      plugin: rule, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_5,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1,   rate_max: 10, unit: degC, mv_label: fan}}
  - {name: cc_1000,   plugin: rule, mv: u1, period: operator,
     params: {cv: C, sp: sp_cc_1000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 100, rate_max: 10, unit: ppm, mv_label: fan}}
  - {name: tc_20,     plugin: rule, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_20,     constraint: upper, u_idle: 0,   u_saturate: 100, pb: 1,   rate_max: 10, unit: degC, mv_label: fan}}
  - {name: tc_0,      plugin: rule, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_0,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1,   rate_max: 10, unit: degC, mv_label: fan}}
  - {name: cc_3000,   plugin: rule, mv: u1, period: operator,
     params: {cv: C, sp: sp_cc_3000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 300, rate_max: 10, unit: ppm, mv_label: fan}}
  - {name: tc_heater, plugin: rule, mv: u2, period: operator,
     params: {cv: T, sp: sp_tc_heater, constraint: lower, u_idle: 0,   u_saturate: 100, pb: 1,   rate_max: 10, unit: degC, mv_label: heater}}
orchestrator:
  plugin: smart_chain
  period: sample
  params:
    mvs:
      u1:
        - init: u0
        - min: [tc_5]
        - max: [cc_1000, tc_20]
        - min: [tc_0]
        - max: [cc_3000]
        - clip: [0, 100]
      u2:
        - direct: tc_heater
        - clip: [0, 100]
    dwell: 0                    # [s]; 0 = off
    takeover_margin: 10         # [% of the MV]; our own reading, see the README
    hold_band: 5                # [% of the MV]; our own reading, see the README
    trend:
      window: 5 min
      full_scale: 100           # [%] the MV change one band of CV maps to
      max_bias: 20              # [%]
      gains:                    # look-ahead times [s], tunable; the paper's names
        T: {name: k_trend_T, value: 0, deadband_per_min: 0.02}   # [K/min]
        C: {name: k_trend_C, value: 0, deadband_per_min: 3}      # [ppm/min]
      agents:                   # the MIN/MAX agents and the constraint each defends
        tc_5:    {cv: T, side: lower, setpoint: sp_tc_5,    band: 1}
        cc_1000: {cv: C, side: upper, setpoint: sp_cc_1000, band: 100}
        tc_20:   {cv: T, side: upper, setpoint: sp_tc_20,   band: 1}
        tc_0:    {cv: T, side: lower, setpoint: sp_tc_0,    band: 1}
        cc_3000: {cv: C, side: upper, setpoint: sp_cc_3000, band: 300}
    guards:
      # Freeze guard, always on: below 3 degC measured, no trend push may
      # raise the fan. No tunable reaches it.
      - {signal: T, below: 3, mv: u1, forbid: raise}
