# The inverse response at the non-minimum-phase point P+, open loop. The
# linearised plant there has a transmission zero at z = +0.0128 1/s; its
# input direction u_z, with G(z) u_z = 0, is (-G12(z), G11(z)) ~ (-1.025, 1)
# (plugins/plant/quadtank/tests, "... transmission zero near +0.013 1/s").
# Along it each level's response has that zero, so each starts the wrong
# way: at 100 s pump v1 steps by -0.500 V and pump v2 by +0.488 V; h1
# first falls (v1 feeds it directly), then rises as tank 3 fills it; h2
# first rises, then falls. Run it with open_loop.yaml:
#   arcmas run scenarios/quadtank/nmp_step.yaml scenarios/quadtank/open_loop.yaml
scenario: nmp_step
description: P+ open loop, a pump step along the zero's input direction at 100 s.
duration: 1500 s
sample_period: 1 s
operator_period: 5 s
seed: 1

solver:                   # rk4, one 1 s step a sample. `arcmas check-solver nmp_step.yaml
                          # open_loop.yaml`: at most 4.0e-9 cm (h1) against the ERK at rtol 1e-11.
  method: rk4

plant:
  plugin: quadtank
  params:
    operating_point: nonminimum_phase

actuators:
  v1: {initial: 3.15}
  v2: {initial: 3.15}

disturbances: {q_d1: 0, q_d2: 0, q_d3: 0, q_d4: 0}

schedules:                # the pump voltages open_loop.yaml applies
  v1_cmd: {steps: [[0 s, 3.15], [100 s, 2.65]]}
  v2_cmd: {steps: [[0 s, 3.15], [100 s, 3.638]]}

metrics:
  h1_min: {kind: min, signal: h1}
  h1_max: {kind: max, signal: h1}
  h2_min: {kind: min, signal: h2}
  h2_max: {kind: max, signal: h2}
