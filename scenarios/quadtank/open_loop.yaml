# No feedback: each pump runs at the voltage a scenario schedules for it
# (signals v1_cmd and v2_cmd), clipped to its range. For open-loop
# experiments such as nmp_step.yaml.
architecture: open_loop
description: Pump voltages from the scenario's schedules v1_cmd and v2_cmd.
agents: []
orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      v1:
        - init: v1_cmd
        - clip: [0, 10]
      v2:
        - init: v2_cmd
        - clip: [0, 10]
