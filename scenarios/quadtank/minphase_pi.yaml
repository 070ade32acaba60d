# Decentralised PI at P- (minimum phase), no overrides.
#
# Pairing. The relative gain array of the linearised plant at P- has
# lambda11 = gamma1 gamma2 / (gamma1 + gamma2 - 1) = 1.40, so the diagonal
# pairing: pump v1 holds h1, pump v2 holds h2 (plugins/plant/quadtank/tests,
# "the RGA pairs ...", computes it from the plant's Jacobian).
#
# Tuning. SIMC (Skogestad 2003) on a first-order-plus-dead-time fit of the
# model's own open-loop response to a 0.1 V step of the paired pump from the
# steady state (two-point fit: tau = 1.5 (t63 - t28), theta = t63 - tau):
#   h1 <- v1: K = 5.246 cm/V, tau = 63.4 s, theta = 0
#   h2 <- v2: K = 5.756 cm/V, tau = 92.2 s, theta = 0
# With no delay the closed-loop time tau_c is free; tau_c = 20 s (about a
# third of the faster time constant) gives Kc = tau / (K tau_c) and
# Ti = min(tau, 4 tau_c):
#   h1 loop: Kc = 0.604 V/cm, Ti = 63.4 s;  h2 loop: Kc = 0.801 V/cm, Ti = 80.0 s
# The plant's unit test "SIMC from the model's step responses" recomputes
# these from the model and checks them.
architecture: minphase_pi
description: P- decentralised PI, diagonal pairing by the RGA, SIMC tuning, no overrides.
agents:  # priority: for `design check` only (the run ignores it); a level loop is a comfort loop
  - {name: level_1, plugin: pi, mv: v1, period: sample, params: {cv: h1, sp: sp_h1, Kc: 0.604, Ti: 63.4}, priority: comfort}
  - {name: level_2, plugin: pi, mv: v2, period: sample, params: {cv: h2, sp: sp_h2, Kc: 0.801, Ti: 80.0}, priority: comfort}
orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      v1:
        - direct: level_1
        - clip: [0, 10]
      v2:
        - direct: level_2
        - clip: [0, 10]
