# The barn's design spec: the plant of the paper's parameter table (the
# cowbarn plugin's defaults, as mixed_4day.yaml uses them) at the operating
# point of the paper's SIMC table, the six constraints of arc_mas.yaml with
# their priorities, the paper's printed digits as the rounding and
# rule_mas.yaml's bands and rates (and llm_mas_b.yaml's Lever B times).
#   arcmas design generate scenarios/cowbarn/design/barn.yaml --out barn_arch
# writes the validation swap, Rule-MAS and B; the first two run Case IIB to
# the same trajectories as arc_mas.yaml and rule_mas.yaml.
design: barn
description: The barn's six constraints on the fan and the heater.
scenario: ../mixed_4day.yaml
at: {u1: 50, u2: 0, n_cows: 80}
tau_c: paper                         # tau_c + theta = 0.6 tau, theta the 20 s actuator lag
# The paper prints Kc to 3 significant digits on the CO2 loops (-0.173) and
# to 4 on the temperature loops (-14.02, +18.08), Ti in whole seconds.
round: {Kc: {significant: 3}, Ti: {decimals: 0}}
rule: {pb: 1, rate_max: 10, period: operator}
mvs:
  - {name: u1, label: fan, init: u0}          # the operator's default fan, a schedule
  - {name: u2, label: heater, direct: true}   # split-parallel heater branch
constraints:
  - {name: tc_5,      cv: T, sp: sp_tc_5,      direction: lower, priority: comfort, mv: u1, round: {Kc: {significant: 4}}, llm_Ti: 30 min}
  - {name: cc_1000,   cv: C, sp: sp_cc_1000,   direction: upper, priority: comfort, mv: u1, pb: 100, llm_Ti: 10 min}
  - {name: tc_20,     cv: T, sp: sp_tc_20,     direction: upper, priority: comfort, mv: u1, round: {Kc: {significant: 4}}, llm_Ti: 30 min}
  - {name: tc_0,      cv: T, sp: sp_tc_0,      direction: lower, priority: safety,  mv: u1, round: {Kc: {significant: 4}}, llm_Ti: 15 min}
  - {name: cc_3000,   cv: C, sp: sp_cc_3000,   direction: upper, priority: safety,  mv: u1, pb: 300, llm_Ti: 10 min}
  - {name: tc_heater, cv: T, sp: sp_tc_heater, direction: lower, priority: comfort, mv: u2, round: {Kc: {significant: 4}}, llm_Ti: 30 min}
