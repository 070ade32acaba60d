# Architecture B's team with each agent written in Python: an AskingAgent
# of emulated_llm_agent.py (beside this file) sends the poll's context to
# the backend `operator` through host.call_llm and maps the answer to a
# request (Lever A); the python operator adds the Lever-B term, clips and
# slews it, and guards the two safety overrides. The backend is the
# emulated stand-in; its calls are recorded in llm/calls.jsonl, and
#   arcmas replay RUN_DIR --out AGAIN
# reproduces the run byte for byte from them.
architecture: llm_python
description: LLM operator agents written in Python (emulated stand-in) and the rule-based selector chain.
llm_backends:
  operator: {plugin: emulated}
llm_deadline: 30 s
agents:  # priority: for `design check` only (the run ignores it); tc_0 and cc_3000 are the paper's safety overrides
  - {name: tc_5,      plugin: python, mv: u1, period: operator,
     params: {module: emulated_llm_agent, class: AskingAgent, lever_b: true, cv: T, sp: sp_tc_5,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1,   Ti: 30 min, rate_max: 10, unit: degC, mv_label: fan, options: &asking {backend: operator}}, priority: comfort}
  - {name: cc_1000,   plugin: python, mv: u1, period: operator,
     params: {module: emulated_llm_agent, class: AskingAgent, lever_b: true, cv: C, sp: sp_cc_1000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 100, Ti: 10 min, rate_max: 10, unit: ppm, mv_label: fan, options: *asking}, priority: comfort}
  - {name: tc_20,     plugin: python, mv: u1, period: operator,
     params: {module: emulated_llm_agent, class: AskingAgent, lever_b: true, cv: T, sp: sp_tc_20,     constraint: upper, u_idle: 0,   u_saturate: 100, pb: 1,   Ti: 30 min, rate_max: 10, unit: degC, mv_label: fan, options: *asking}, priority: comfort}
  - {name: tc_0,      plugin: python, mv: u1, period: operator,
     params: {module: emulated_llm_agent, class: AskingAgent, lever_b: true, cv: T, sp: sp_tc_0,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1,   Ti: 15 min, rate_max: 10, unit: degC, mv_label: fan,
              safety_override: true, options: *asking}, priority: safety}
  - {name: cc_3000,   plugin: python, mv: u1, period: operator,
     params: {module: emulated_llm_agent, class: AskingAgent, lever_b: true, cv: C, sp: sp_cc_3000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 300, Ti: 10 min, rate_max: 10, unit: ppm, mv_label: fan,
              safety_override: true, options: *asking}, priority: safety}
  - {name: tc_heater, plugin: python, mv: u2, period: operator,
     params: {module: emulated_llm_agent, class: AskingAgent, lever_b: true, cv: T, sp: sp_tc_heater, constraint: lower, u_idle: 0,   u_saturate: 100, pb: 1,   Ti: 30 min, rate_max: 10, unit: degC, mv_label: heater, options: *asking}, priority: comfort}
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
