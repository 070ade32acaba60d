# The blending tank's design spec: the level held at its setpoint by the
# water valve (a loop), the concentration kept in its 115 to 125 g/L band
# by two guards on the concentrate valve, whose first stage is its manual
# setting. The pairing is left to the RGA (u_water is the only MV free for
# the loop; the guards take the MV with the larger relative gain on c), the
# gains to SIMC with the paper's rule, rounded to three digits as
# blend_pi.yaml has them.
#   arcmas design generate examples/design_plant/blend_spec.yaml --out blend_gen
design: blend
description: The syrup blender's level loop and its concentration band.
scenario: blend_day.yaml
tau_c: paper
round: {Kc: {significant: 3}, Ti: {decimals: 0}}
# blend_rule.yaml's band for c (g/L), with its memory; B without the
# chain's rate limit (see the walk-through: the guards slew on their own).
rule: {pb: 40, rate_max: 10, period: operator, lever_b: true, chain_rate_limit: false}
mvs:
  - {name: u_conc, label: concentrate valve, init: u_conc_manual}
  - {name: u_water, label: water valve}
loops:
  - {name: level, cv: h, sp: sp_level}
constraints:
  - {name: c_lo, cv: c, sp: c_low, direction: lower, priority: comfort, llm_Ti: 400 s}
  - {name: c_hi, cv: c, sp: c_high, direction: upper, priority: comfort, llm_Ti: 400 s}
