# Architecture C (llm_mas_c.yaml, see there) with Lever C's continuous target:
# an answer may carry u_target, the request itself between u_idle and
# u_saturate, which replaces the request its mode and intensity give; Lever
# B's term is added to it as to any request (llm operator,
# `continuous_target`). No hysteresis. The state template asks for it
# (prompts/operator_state_leverc.txt); the emulated stand-in answers it at
# the rule's exact alpha. Everything else is llm_mas_c.yaml's.
# Lever C, the paper's remedy for the mode chatter it leaves to future work
# (docs/lever-c.md). Hysteresis margins, chosen before any run
# and not tuned to a result: a quarter of each agent's proportional band
# (0.25 K on the 1 K temperature bands, 25 ppm on cc_1000's 100 ppm), about
# 2.5 sigma of the T sensor's noise and 1.7 sigma of the C sensor's. Only the
# four comfort agents carry Lever C; the two safety overrides (tc_0,
# cc_3000) keep their plain law, so no margin delays a freeze or sick-cow
# action.
architecture: llm_mas_c_target
description: LLM operator agents, the smart orchestrator and an LLM supervisor (emulated stand-ins by default), with Lever C (continuous target).
llm_backends:
  operator: {plugin: emulated}
  supervisor: {plugin: emulated}
llm_deadline: 30 s
prompts:
  operator_system: prompts/operator_system.txt
  operator_identity: prompts/operator_identity.txt
  operator_state: prompts/operator_state.txt
  operator_state_leverc: prompts/operator_state_leverc.txt
  supervisor_system: prompts/supervisor_system.txt
  supervisor_state: prompts/supervisor_state.txt
agents:  # priority: for `design check` only (the run ignores it); tc_0 and cc_3000 are the paper's safety overrides
  - {name: tc_5,      plugin: llm, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_5,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1,   Ti: 30 min, rate_max: 10, continuous_target: true, unit: degC, mv_label: fan,
              prompts: &operator_prompts {system: operator_system, identity: operator_identity, state: operator_state_leverc}}, priority: comfort}
  - {name: cc_1000,   plugin: llm, mv: u1, period: operator,
     params: {cv: C, sp: sp_cc_1000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 100, Ti: 10 min, rate_max: 10, continuous_target: true, unit: ppm, mv_label: fan,
              prompts: *operator_prompts}, priority: comfort}
  - {name: tc_20,     plugin: llm, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_20,     constraint: upper, u_idle: 0,   u_saturate: 100, pb: 1,   Ti: 30 min, rate_max: 10, continuous_target: true, unit: degC, mv_label: fan,
              prompts: *operator_prompts}, priority: comfort}
  - {name: tc_0,      plugin: llm, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_0,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1,   Ti: 15 min, rate_max: 10, unit: degC, mv_label: fan,
              safety_override: true, prompts: {system: operator_system, identity: operator_identity, state: operator_state}}, priority: safety}
  - {name: cc_3000,   plugin: llm, mv: u1, period: operator,
     params: {cv: C, sp: sp_cc_3000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 300, Ti: 10 min, rate_max: 10, unit: ppm, mv_label: fan,
              safety_override: true, prompts: {system: operator_system, identity: operator_identity, state: operator_state}}, priority: safety}
  - {name: tc_heater, plugin: llm, mv: u2, period: operator,
     params: {cv: T, sp: sp_tc_heater, constraint: lower, u_idle: 0,   u_saturate: 100, pb: 1,   Ti: 30 min, rate_max: 10, continuous_target: true, unit: degC, mv_label: heater,
              prompts: *operator_prompts}, priority: comfort}
orchestrator:
  # The smart orchestrator: the same network as selector_chain (evaluated
  # by the same code), plus dwell, trend anticipation and the freeze guard.
  # The starting values below are in force until the supervisor's first
  # accepted answer (at t = 0); the supervisor may set dwell_s in
  # [10, 600] s and each trend gain in [0, 500].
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
        - rate_limit: 10
      u2:
        - direct: tc_heater
        - clip: [0, 100]
        - rate_limit: 10
    # Rules and units: plugins/orchestrator/smart_chain/README.md. Our
    # choices, not the paper's, fixed before any run of Architecture C:
    # the trend window 5 min (the least-squares rate of the 0.1 K / 15 ppm
    # noisy measurement over 151 samples scatters by about 0.006 K/min and
    # 0.8 ppm/min, one sigma); rate deadbands of about 3.5 of those sigmas
    # (0.02 K/min, 3 ppm/min); bands = each agent's proportional band, so a
    # gain k [s] pushes a proposal by what the agent's own band gives for
    # the CV change predicted k seconds ahead; max_bias 20 % of the fan;
    # takeover margin 10 %; hold band 5 % (the rule agents' proposals carry
    # about 10 % of noise from 0.1 K on a 1 K band; without a band, dwell
    # would act only where two agents share a stage, max: [cc_1000, tc_20]).
    dwell: 60 s                 # tunable dwell_s; 0 = off
    takeover_margin: 10         # [% of the MV]; our own reading
    hold_band: 5                # [% of the MV]; our own reading
    trend:
      window: 5 min
      full_scale: 100           # [%] the MV change one band of CV maps to
      max_bias: 20              # [%]
      gains:                    # look-ahead times [s], tunable under the paper's names
        T: {name: k_trend_T, value: 100, deadband_per_min: 0.02}   # [K/min]
        C: {name: k_trend_C, value: 100, deadband_per_min: 3}      # [ppm/min]
      agents:                   # the MIN/MAX agents and the constraint each defends
        tc_5:    {cv: T, side: lower, setpoint: sp_tc_5,    band: 1}
        cc_1000: {cv: C, side: upper, setpoint: sp_cc_1000, band: 100}
        tc_20:   {cv: T, side: upper, setpoint: sp_tc_20,   band: 1}
        tc_0:    {cv: T, side: lower, setpoint: sp_tc_0,    band: 1}
        cc_3000: {cv: C, side: upper, setpoint: sp_cc_3000, band: 300}
    guards:
      # The freeze guard, always on and not tunable: while the measured T
      # is below 3 degC no trend push may raise the fan.
      - {signal: T, below: 3, mv: u1, forbid: raise}
supervisor:
  plugin: llm_supervisor
  rate_window: 600 s
  params:
    backend: supervisor
    prompts: {system: supervisor_system, state: supervisor_state}
    # The regime rules and the parameter table. They are the same in
    # llm_mas_c.yaml and smart_mas_scheduled.yaml (a test checks it), and
    # were written down before any run of Architecture C was measured; they
    # are not to be retuned to the paper's C row. The rules are tried in
    # order and the first that holds wins, so the safety regimes come first.
    # Rates are per minute, the least-squares slope of the measured samples
    # of the last rate_window (600 s): with the scenarios' sensor noise
    # (15 ppm, 0.1 K) the slope of a flat signal scatters by about
    # 0.3 ppm/min and 0.002 K/min, well inside the thresholds below.
    classification:
      regimes: [nominal, cold, hot-saturation, noise-chatter, sick-risk, transient]
      rules:
        # sick-risk: C above 1500 ppm and climbing.
        - regime: sick-risk
          when: {cv: C, above: 1500, rate_above: 1}
        # cold: the heater saturated, with T falling or below 5 degC.
        - regime: cold
          when: {all: [{mv: u2, above: 95},
                       {any: [{cv: T, below: 5}, {cv: T, rate_below: -0.01}]}]}
        # hot-saturation: T rising near 20 degC (above 19) with the fan at
        # or near 100 %.
        - regime: hot-saturation
          when: {all: [{cv: T, above: 19, rate_above: 0.01}, {mv: u1, above: 95}]}
        # noise-chatter: an agent on each CV inside its band (mode ACTIVE,
        # i.e. near its selector boundary) and the fan's winner flipping at
        # least 4 times within the window.
        - regime: noise-chatter
          when: {all: [{some_agent: {cv: T, mode: ACTIVE}},
                       {some_agent: {cv: C, mode: ACTIVE}},
                       {mv: u1, switches_at_least: 4}]}
        # transient: a fast change of either CV (3 K/h, 1200 ppm/h).
        - regime: transient
          when: {any: [{cv: T, abs_rate_above: 0.05}, {cv: C, abs_rate_above: 20}]}
      otherwise: nominal
      # Per regime, a value for every tunable of the orchestrator, within
      # the supervisor's bounds (dwell_s in [10, 600] s, each gain in
      # [0, 500]). The paper names a fourth knob, "memory", in its
      # architecture descriptions, but its supervisor prompt and answer
      # schema carry only these three; we follow the prompt and the schema.
      table:
        nominal:        {dwell_s: 60,  k_trend_T: 100, k_trend_C: 100}
        cold:           {dwell_s: 30,  k_trend_T: 300, k_trend_C: 0}
        hot-saturation: {dwell_s: 30,  k_trend_T: 200, k_trend_C: 100}
        noise-chatter:  {dwell_s: 300, k_trend_T: 0,   k_trend_C: 0}
        sick-risk:      {dwell_s: 30,  k_trend_T: 50,  k_trend_C: 400}
        transient:      {dwell_s: 120, k_trend_T: 150, k_trend_C: 150}
