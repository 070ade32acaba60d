# Decentralised PI at P+ (non-minimum phase), no overrides.
#
# Pairing. At P+ the relative gain array of the linearised plant has
# lambda11 = gamma1 gamma2 / (gamma1 + gamma2 - 1) = -0.64: the diagonal
# pairing would put a negative relative gain in the loop, so the loops are
# crossed (lambda12 = 1.64): pump v2 holds h1, pump v1 holds h2
# (plugins/plant/quadtank/tests, "the RGA pairs ...", computes it from the
# plant's Jacobian).
#
# Tuning. SIMC (Skogestad 2003) on a first-order-plus-dead-time fit of the
# model's own open-loop response to a 0.1 V step of the paired pump from the
# steady state (two-point fit: tau = 1.5 (t63 - t28), theta = t63 - tau).
# The paired responses pass through an upper tank, so they show a delay:
#   h1 <- v2: K = 4.919 cm/V, tau = 85.1 s, theta = 24.6 s
#   h2 <- v1: K = 5.195 cm/V, tau = 124.6 s, theta = 36.0 s
# SIMC's tight rule tau_c = theta would give 25 s and 36 s; tau_c = 40 s
# for both, above both delays and about half of 1/z = 78 s for the zero at
# +0.0128 1/s, gives Kc = tau / (K (tau_c + theta)), Ti = min(tau, 4 (tau_c + theta)):
#   h1 loop (v2): Kc = 0.268 V/cm, Ti = 85.1 s;  h2 loop (v1): Kc = 0.316 V/cm, Ti = 124.6 s
# The plant's unit test "SIMC from the model's step responses" recomputes
# these from the model and checks them.
architecture: nonminphase_pi
description: P+ decentralised PI, crossed pairing by the RGA, SIMC tuning, no overrides.
agents:  # priority: for `design check` only (the run ignores it); a level loop is a comfort loop
  - {name: level_2, plugin: pi, mv: v1, period: sample, params: {cv: h2, sp: sp_h2, Kc: 0.316, Ti: 124.6}, priority: comfort}
  - {name: level_1, plugin: pi, mv: v2, period: sample, params: {cv: h1, sp: sp_h1, Kc: 0.268, Ti: 85.1}, priority: comfort}
orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      v1:
        - direct: level_2
        - clip: [0, 10]
      v2:
        - direct: level_1
        - clip: [0, 10]
