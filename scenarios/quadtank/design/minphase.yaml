# The quadruple tank's design spec at P- (minimum phase), where the host
# solves the steady state under both pumps at 3.00 V (minphase.yaml's
# initial state): two level loops, each paired with a pump by the RGA of
# the two levels, and an overflow guard on each upper tank that overrides
# the loop on the pump that fills it, paired by the RGA of the two upper
# levels.
#   arcmas design generate scenarios/quadtank/design/minphase.yaml --out qt_minphase
# writes the validation swap (the override variant: PI loops and PI
# guards), Rule-MAS and B (rule and LLM guards; the loops stay PI) and the
# same chain as the hard-coded quadtank_pi controller.
design: qt_minphase
description: The quadruple tank at P-, two level loops and two overflow guards.
scenario: ../minphase.yaml
# No delay in any pair (the pumps have no lag), so tau_c is the designer's
# choice: about a third of the faster level's time constant for the loops,
# faster for the guards, which must act before a tank reaches its limit.
tau_c: 20 s
round: {Kc: {significant: 3}, Ti: {decimals: 1}}
rule: {pb: 2, rate_max: 300, period: operator}   # the guards of minphase_rule.yaml
mvs:
  - {name: v1, label: pump v1}
  - {name: v2, label: pump v2}
loops:
  - {name: level_1, cv: h1, sp: sp_h1}
  - {name: level_2, cv: h2, sp: sp_h2}
constraints:
  - {name: guard_4, cv: h4, sp: h_guard, direction: upper, priority: safety, tau_c: 10 s}
  - {name: guard_3, cv: h3, sp: h_guard, direction: upper, priority: safety, tau_c: 10 s}
controller:
  plugin: quadtank_pi
  params:
    v1:
      loop:  {name: level_1, cv: h1, sp: sp_h1, Kc: "${level_1.Kc}", Ti: "${level_1.Ti}"}
      guard: {name: guard_4, cv: h4, sp: h_guard, Kc: "${guard_4.Kc}", Ti: "${guard_4.Ti}"}
    v2:
      loop:  {name: level_2, cv: h2, sp: sp_h2, Kc: "${level_2.Kc}", Ti: "${level_2.Ti}"}
      guard: {name: guard_3, cv: h3, sp: h_guard, Kc: "${guard_3.Kc}", Ti: "${guard_3.Ti}"}
