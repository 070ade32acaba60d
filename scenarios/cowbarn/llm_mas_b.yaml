# Architecture B: the six roles as LLM operator agents under the rule-based
# selector_chain orchestrator. Each agent polls at the scenario's
# operator_period (60 s on case_iib, 5 min on mixed_4day); its proposal is
# held between polls. Every poll builds the three-layer prompt, asks the
# backend for {mode, intensity, rationale}, and turns the answer into a
# request through Lever A (direction from u_idle/u_saturate only), Lever B
# (one-sided integrator, Ti below), the slew clamp and the clip; any failure
# falls through to the rule proposal. tc_0 and cc_3000 are safety overrides:
# the guard holds them to their proportional envelope (rule value + Lever B).
#
# The default backend is `emulated`, an offline deterministic STAND-IN for a
# local model (it answers the recommended mode). To use a live server:
#   --set llm_backends.operator.plugin=openai_compat
#   --set llm_backends.operator.base_url=http://127.0.0.1:8080/v1
#   --set llm_backends.operator.model=qwen2.5-7b-instruct
architecture: llm_mas_b
description: LLM operator agents (emulated stand-in by default) and the rule-based selector chain.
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
agents:  # priority: for `design check` only (the run ignores it); tc_0 and cc_3000 are the paper's safety overrides
  - {name: tc_5,      plugin: llm, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_5,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1,   Ti: 30 min, rate_max: 10, unit: degC, mv_label: fan,
              prompts: &operator_prompts {system: operator_system, identity: operator_identity, state: operator_state}}, priority: comfort}
  - {name: cc_1000,   plugin: llm, mv: u1, period: operator,
     params: {cv: C, sp: sp_cc_1000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 100, Ti: 10 min, rate_max: 10, unit: ppm, mv_label: fan,
              prompts: *operator_prompts}, priority: comfort}
  - {name: tc_20,     plugin: llm, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_20,     constraint: upper, u_idle: 0,   u_saturate: 100, pb: 1,   Ti: 30 min, rate_max: 10, unit: degC, mv_label: fan,
              prompts: *operator_prompts}, priority: comfort}
  - {name: tc_0,      plugin: llm, mv: u1, period: operator,
     params: {cv: T, sp: sp_tc_0,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1,   Ti: 15 min, rate_max: 10, unit: degC, mv_label: fan,
              safety_override: true, prompts: *operator_prompts}, priority: safety}
  - {name: cc_3000,   plugin: llm, mv: u1, period: operator,
     params: {cv: C, sp: sp_cc_3000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 300, Ti: 10 min, rate_max: 10, unit: ppm, mv_label: fan,
              safety_override: true, prompts: *operator_prompts}, priority: safety}
  - {name: tc_heater, plugin: llm, mv: u2, period: operator,
     params: {cv: T, sp: sp_tc_heater, constraint: lower, u_idle: 0,   u_saturate: 100, pb: 1,   Ti: 30 min, rate_max: 10, unit: degC, mv_label: heater,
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
