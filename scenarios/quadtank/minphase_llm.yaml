# P-: minphase_rule.yaml with the guards played by LLM operators. The
# backend is `emulated`, an offline deterministic STAND-IN for a model (it
# answers the mode the rule recommends, at the rule's intensity), named in
# every run's manifest and in `arcmas compare`'s table. Each guard renders
# the tank's own prompt files (prompts/guard_*.txt) at every poll. The
# guards have no integral memory (lever_b false), as the rule guards.
# A live server instead:
#   --set llm_backends.operator.plugin=openai_compat
#   --set llm_backends.operator.base_url=http://127.0.0.1:8080/v1
architecture: minphase_llm
description: P- decentralised PI with LLM-operator overflow guards (emulated stand-in) in MIN selectors.
llm_backends:
  operator: {plugin: emulated}
llm_deadline: 30 s
prompts:
  guard_system: prompts/guard_system.txt
  guard_identity: prompts/guard_identity.txt
  guard_state: prompts/guard_state.txt
agents:  # priority: for `design check` only (the run ignores it); the overflow guards are safety overrides
  - {name: level_1, plugin: pi, mv: v1, period: sample, params: {cv: h1, sp: sp_h1, Kc: 0.604, Ti: 63.4}, priority: comfort}
  - {name: guard_4, plugin: llm, mv: v1, period: operator,
     params: {cv: h4, sp: h_guard, constraint: upper, u_idle: 10, u_saturate: 0, pb: 2, rate_max: 300,
              lever_b: false, mv_label: pump v1,
              prompts: {system: guard_system, identity: guard_identity, state: guard_state}}, priority: safety}
  - {name: level_2, plugin: pi, mv: v2, period: sample, params: {cv: h2, sp: sp_h2, Kc: 0.801, Ti: 80.0}, priority: comfort}
  - {name: guard_3, plugin: llm, mv: v2, period: operator,
     params: {cv: h3, sp: h_guard, constraint: upper, u_idle: 10, u_saturate: 0, pb: 2, rate_max: 300,
              lever_b: false, mv_label: pump v2,
              prompts: {system: guard_system, identity: guard_identity, state: guard_state}}, priority: safety}
orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      v1:
        - direct: level_1
        - min: [guard_4]
        - clip: [0, 10]
      v2:
        - direct: level_2
        - min: [guard_3]
        - clip: [0, 10]
