# Architecture A, the monolithic ARC block: six SIMC-tuned PI loops and the
# selector chain hard-coded in one controller plugin (cowbarn_arc):
#   u1 = clip(MAX(MIN(MAX(MIN(u0, tc_5), cc_1000, tc_20), tc_0), cc_3000), 0, 100)
#   u2 = clip(tc_heater, 0, 100)       (split-parallel heater)
# Gains from the paper's SIMC table at u1 = 50 %, 80 cows.
architecture: arc
description: ARC baseline (Architecture A) as one hard-coded controller.
controller:
  plugin: cowbarn_arc
  period: sample          # 2 s
  params:
    tc_5:      {cv: T, sp: sp_tc_5,      Kc: -14.02, Ti: 334 s}
    cc_1000:   {cv: C, sp: sp_cc_1000,   Kc: -0.173, Ti: 387 s}
    tc_20:     {cv: T, sp: sp_tc_20,     Kc: -14.02, Ti: 334 s}
    tc_0:      {cv: T, sp: sp_tc_0,      Kc: -14.02, Ti: 334 s}
    cc_3000:   {cv: C, sp: sp_cc_3000,   Kc: -0.173, Ti: 387 s}
    tc_heater: {cv: T, sp: sp_tc_heater, Kc: 18.08,  Ti: 334 s}
