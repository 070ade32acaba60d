architecture: tank_mas
description: >
  A PI loop on the level, a rule agent defending the lower temperature limit
  and an LLM agent (the emulated stand-in) defending the upper one, arbitrated
  by a MAX and a MIN selector on the element's power, whose manual setting
  (500 kW) the two guards override.
llm_backends:
  operator: {plugin: emulated}
llm_deadline: 30 s
prompts:                    # beside this file: prompts/*.txt
  tank_system: prompts/system.txt
  tank_identity: prompts/identity.txt
  tank_state: prompts/state.txt
agents:
  - {name: level, plugin: pi, mv: valve, period: sample,
     params: {cv: h, sp: sp_level, Kc: 200, Ti: 200 s}}         # Kc in % per m; more valve raises h
  - {name: warm, plugin: rule, mv: power, period: operator,
     params: {cv: T, sp: sp_warm, constraint: lower, u_idle: 0, u_saturate: 2000, pb: 2,   # power in kW
              lever_b: true, Ti: 10 min, rate_max: 20, mv_label: power}}
  - {name: hot, plugin: llm, mv: power, period: operator,
     params: {cv: T, sp: sp_hot, constraint: upper, u_idle: 2000, u_saturate: 0, pb: 2,
              Ti: 10 min, rate_max: 20, mv_label: power,
              prompts: {system: tank_system, identity: tank_identity, state: tank_state}}}
orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      valve:
        - direct: level
        - clip: [0, 100]
      power:
        - init: 500             # kW: the element's manual setting, which the guards override
        - max: [warm]
        - min: [hot]
        - clip: [0, 2000]       # kW: the plant's range (p_max = 2 MW)
