# Architecture B for the blending tank: the three roles of blend_rule.yaml as
# LLM operator agents (the same bands, Lever B times and slew limit, from the
# same reasons) under the same selector chain, polled every 60 s. Each poll
# renders the prompt templates in prompts/, asks the backend for {mode,
# intensity, rationale} and turns the answer into a request; a failed answer
# falls through to the rule's proposal.
#
# The backend is `emulated`, an offline deterministic STAND-IN for a model
# (it answers the rule's recommended mode). For a live server:
#   --set llm_backends.operator.plugin=openai_compat
#   --set llm_backends.operator.base_url=http://127.0.0.1:8080/v1
#   --set llm_backends.operator.model=NAME
architecture: blend_llm
description: LLM agents (emulated stand-in) for the blending tank's level and concentration band, under the selector chain.
llm_backends:
  operator: {plugin: emulated}
llm_deadline: 30 s
prompts:                    # beside this file
  blend_system: prompts/system.txt
  blend_identity: prompts/identity.txt
  blend_state: prompts/state.txt
agents:
  - {name: level, plugin: llm, mv: u_water, period: operator,
     params: {cv: h, sp: sp_level, constraint: lower, u_idle: 0, u_saturate: 100, pb: 0.5,
              Ti: 800 s, rate_max: 10, mv_label: water valve,
              prompts: &blend_prompts {system: blend_system, identity: blend_identity, state: blend_state}},
     priority: comfort}
  - {name: c_lo,  plugin: llm, mv: u_conc, period: operator,
     params: {cv: c, sp: c_low, constraint: lower, u_idle: 0, u_saturate: 100, pb: 40,
              Ti: 400 s, rate_max: 10, mv_label: concentrate valve, prompts: *blend_prompts},
     priority: comfort}
  - {name: c_hi,  plugin: llm, mv: u_conc, period: operator,
     params: {cv: c, sp: c_high, constraint: upper, u_idle: 100, u_saturate: 0, pb: 40,
              Ti: 400 s, rate_max: 10, mv_label: concentrate valve, prompts: *blend_prompts},
     priority: comfort}
orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      u_water:
        - direct: level
        - clip: [0, 100]
      u_conc:
        - init: u_conc_manual
        - max: [c_lo]
        - min: [c_hi]
        - clip: [0, 100]
