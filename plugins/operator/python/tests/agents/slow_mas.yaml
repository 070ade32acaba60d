# One agent that takes longer than its max_wall_s at its first poll: the
# run fails with the line of that key.
architecture: slow_python
description: A Python agent slower than its wall-clock limit.
agents:
  - {name: tc_heater, plugin: python, mv: u2, period: operator,
     params: {module: hostile, class: Slow, cv: T, sp: sp_tc_heater, constraint: lower, u_idle: 0, u_saturate: 100, pb: 1,
              options: {sleep_s: 0.3},
              max_wall_s: 0.05}}
orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      u1:
        - init: u0
        - clip: [0, 100]
      u2:
        - direct: tc_heater
        - clip: [0, 100]
