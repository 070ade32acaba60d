# Architecture B (llm_mas_b.yaml, see there) with Lever C's hysteresis on the mode transitions:
# a mode change an answer asks for takes effect only once v is more than h
# outside the zone of the mode in force; until then that mode stays, with
# its own request (llm operator, `hysteresis`). The state template says so
# (prompts/operator_state_leverc.txt). Everything else is llm_mas_b.yaml's.
# Lever C, the paper's remedy for the mode chatter it leaves to future work
# (docs/lever-c.md). Hysteresis margins, chosen before any run
# and not tuned to a result: a quarter of each agent's proportional band
# (0.25 K on the 1 K temperature bands, 25 ppm on cc_1000's 100 ppm), about
# 2.5 sigma of the T sensor's noise and 1.7 sigma of the C sensor's. Only the
# four comfort agents carry Lever C; the two safety overrides (tc_0,
# cc_3000) keep their plain law, so no margin delays a freeze or sick-cow
# action.
architecture: llm_mas_b_hyst
description: LLM operator agents (emulated stand-in by default) and the rule-based selector chain, with Lever C (hysteresis).
llm_backends:
  operator: {plugin: emulated}
llm_deadline: 30 s
# The three-layer prompt, as template files beside this one (see the README
# for the placeholders). The system message has none, so every agent sends
# the same bytes; identity and state are filled in from each agent's
# parameters and from every poll. Each agent names them in its params.
prompts:
  operator_system: prompts/operator_system.txt
  operator_identity: prompts/operator_identity.txt
  operator_state: prompts/operator_state.txt
  operator_state_leverc: prompts/operator_state_leverc.txt
agents:  # priority: for `design check` only (the run ignores it); tc_0 and cc_3000 are the paper's safety overrides
  - {name: tc_5,      plugin: llm, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_5,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1,   Ti: 30 min, rate_max: 10, hysteresis: 0.25, unit: degC, mv_label: fan,
              prompts: &operator_prompts {system: operator_system, identity: operator_identity, state: operator_state_leverc}}, priority: comfort}
  - {name: cc_1000,   plugin: llm, mv: u1, period: operator,
     params: {cv: C, sp: sp_cc_1000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 100, Ti: 10 min, rate_max: 10, hysteresis: 25, unit: ppm, mv_label: fan,
              prompts: *operator_prompts}, priority: comfort}
  - {name: tc_20,     plugin: llm, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_20,     constraint: upper, u_idle: 0,   u_saturate: 100, pb: 1,   Ti: 30 min, rate_max: 10, hysteresis: 0.25, unit: degC, mv_label: fan,
              prompts: *operator_prompts}, priority: comfort}
  - {name: tc_0,      plugin: llm, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_0,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1,   Ti: 15 min, rate_max: 10, unit: degC, mv_label: fan,
              safety_override: true, prompts: {system: operator_system, identity: operator_identity, state: operator_state}}, priority: safety}
  - {name: cc_3000,   plugin: llm, mv: u1, period: operator,
     params: {cv: C, sp: sp_cc_3000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 300, Ti: 10 min, rate_max: 10, unit: ppm, mv_label: fan,
              safety_override: true, prompts: {system: operator_system, identity: operator_identity, state: operator_state}}, priority: safety}
  - {name: tc_heater, plugin: llm, mv: u2, period: operator,
     params: {cv: T, sp: sp_tc_heater, constraint: lower, u_idle: 0,   u_saturate: 100, pb: 1,   Ti: 30 min, rate_max: 10, hysteresis: 0.25, unit: degC, mv_label: heater,
              prompts: *operator_prompts}, priority: comfort}
orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      # The rule-based chain, plus the paper's per-sample move suppression on
      # both MVs for the LLM architectures (rate_limit, off unless declared):
      # 10 %/min, the agents' own rate_max, so each poll's step is spread over
      # the next minute instead of landing in one 2 s sample.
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
