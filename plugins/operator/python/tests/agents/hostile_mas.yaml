# Rule-MAS's chain with five of its agents misbehaving, one way each
# (hostile.py, broken_import.py); the heater's agent is a well-behaved
# RuleAgent. Every poll of a hostile agent falls through to the rule value,
# so the run completes with the Rule-MAS trajectory.
architecture: hostile_python
description: Hostile Python agents on the Rule-MAS chain.
agents:
  - {name: tc_5,      plugin: python, mv: u1, period: operator,
     params: {module: hostile, class: Raises,         cv: T, sp: sp_tc_5,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1}}
  - {name: cc_1000,   plugin: python, mv: u1, period: operator,
     params: {module: hostile, class: ReturnsNan,     cv: C, sp: sp_cc_1000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 100}}
  - {name: tc_20,     plugin: python, mv: u1, period: operator,
     params: {module: hostile, class: ReturnsString,  cv: T, sp: sp_tc_20,     constraint: upper, u_idle: 0,   u_saturate: 100, pb: 1}}
  - {name: tc_0,      plugin: python, mv: u1, period: operator,
     params: {module: broken_import, class: Agent,    cv: T, sp: sp_tc_0,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1}}
  - {name: cc_3000,   plugin: python, mv: u1, period: operator,
     params: {module: hostile, class: MissesKey,      cv: C, sp: sp_cc_3000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 300}}
  - {name: tc_heater, plugin: python, mv: u2, period: operator,
     params: {module: rule_agent, class: RuleAgent, path: ../../../../../examples/python_agents,
              cv: T, sp: sp_tc_heater, constraint: lower, u_idle: 0,   u_saturate: 100, pb: 1}}
orchestrator:
  plugin: selector_chain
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
