# Rule-MAS with its six agents written in Python: each is a RuleAgent of
# rule_agent.py (beside this file), which computes the rule operator's banded
# request; the python operator then shapes it as it shapes any agent's
# answer (clip, slew, clip). On Case IIB the trajectory is byte-identical to
# scenarios/cowbarn/rule_mas.yaml's:
#   arcmas run scenarios/cowbarn/case_iib.yaml examples/python_agents/rule_mas_python.yaml
architecture: rule_mas_python
description: The Rule-MAS team with each rule agent written in Python (rule_agent.py).
agents:  # priority: for `design check` only (the run ignores it); tc_0 and cc_3000 are the paper's safety overrides
  - {name: tc_5,      plugin: python, mv: u1, period: operator,
     params: {module: rule_agent, class: RuleAgent, cv: T, sp: sp_tc_5,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1,   rate_max: 10, unit: degC, mv_label: fan}, priority: comfort}
  - {name: cc_1000,   plugin: python, mv: u1, period: operator,
     params: {module: rule_agent, class: RuleAgent, cv: C, sp: sp_cc_1000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 100, rate_max: 10, unit: ppm, mv_label: fan}, priority: comfort}
  - {name: tc_20,     plugin: python, mv: u1, period: operator,
     params: {module: rule_agent, class: RuleAgent, cv: T, sp: sp_tc_20,     constraint: upper, u_idle: 0,   u_saturate: 100, pb: 1,   rate_max: 10, unit: degC, mv_label: fan}, priority: comfort}
  - {name: tc_0,      plugin: python, mv: u1, period: operator,
     params: {module: rule_agent, class: RuleAgent, cv: T, sp: sp_tc_0,      constraint: lower, u_idle: 100, u_saturate: 0,   pb: 1,   rate_max: 10, unit: degC, mv_label: fan}, priority: safety}
  - {name: cc_3000,   plugin: python, mv: u1, period: operator,
     params: {module: rule_agent, class: RuleAgent, cv: C, sp: sp_cc_3000,   constraint: upper, u_idle: 0,   u_saturate: 100, pb: 300, rate_max: 10, unit: ppm, mv_label: fan}, priority: safety}
  - {name: tc_heater, plugin: python, mv: u2, period: operator,
     params: {module: rule_agent, class: RuleAgent, cv: T, sp: sp_tc_heater, constraint: lower, u_idle: 0,   u_saturate: 100, pb: 1,   rate_max: 10, unit: degC, mv_label: heater}, priority: comfort}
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
