# Architecture D, the monolith ablation: one LLM sets both MVs directly.
# No operator agents, no selector chain, no orchestrator: the priority of
# the five limits is only written in its prompt, and the model must apply
# it itself. Everything else is as for B: the same plant and scenario, a
# call every 60 s (the operators' cadence on Case IIB), and the same
# per-sample move suppression on u1 and u2 (10 %/min), here applied by the
# host to the controller's held command.
#
# Each call shows the measured C and T (never T_out or the cow count), the
# five limits with their rank, their bound now and the actuator moves that
# help, the defaults now, the previous command and the last 3 calls. The
# ranks follow the paper's monolith prompt (sick, freeze, CO2 comfort, warm,
# cool), which is not the order of the chain's stages.
#
# The default backend is `emulated`, an offline deterministic STAND-IN: not
# a language model, but a fixed single-context policy (each limit's
# proportional demand, averaged per actuator with weights demand / rank;
# see plugins/llm/emulated/monolith_answer.hpp). Its numbers say nothing of
# what a real model does; the paper's D row is for a real 7B model. To ask
# an OpenAI-compatible server (llama.cpp's llama-server, vLLM) instead:
#   --set llm_backends.monolith.plugin=openai_compat
#   --set llm_backends.monolith.base_url=http://127.0.0.1:8080/v1
#   --set llm_backends.monolith.model=qwen2.5-7b-instruct
architecture: monolith_d
description: One LLM sets the fan and the heater directly (emulated stand-in by default); host move suppression.
llm_backends:
  monolith: {plugin: emulated}
llm_deadline: 30 s
prompts:
  monolith_system: prompts/monolith_system.txt
  monolith_state: prompts/monolith_state.txt
controller:
  plugin: llm_monolith
  period: sample
  # Applied by the host at every sample, after the controller: the clip to
  # the actuators' range, then the move limit (%/min), as B's chain does.
  conditioning:
    u1: {clip: [0, 100], rate_limit: 10}
    u2: {clip: [0, 100], rate_limit: 10}
  params:
    backend: monolith
    llm_period: 60 s
    history: 3
    prompts: {system: monolith_system, state: monolith_state}
    cvs:
      C: {label: CO2, unit: ppm, decimals: 1}
      T: {label: indoor temperature, unit: degC, decimals: 1}
    mvs:
      u1: {label: fan, unit: "%", range: [0, 100], default: u0,
           effect: "More fan lowers CO2 and lowers the temperature (cheap)"}
      u2: {label: heater, unit: "%", range: [0, 100], default: 0,
           effect: "More heater raises the temperature only (expensive; it may saturate in deep cold)"}
    # Bands: how far past a bound counts as a full violation (the emulated
    # stand-in reads them); the same as the operators' proportional bands.
    constraints:
      - {name: sick,   rank: 1, label: safety,  cv: C, side: upper, bound: sp_cc_3000, band: 300, mvs: {u1: raise},
         note: "raise the fan even if it cools"}
      - {name: freeze, rank: 2, label: safety,  cv: T, side: lower, bound: sp_tc_0,    band: 1,   mvs: {u1: lower},
         note: "lower the fan; accept CO2 above its comfort limit but below the sick limit"}
      - {name: air,    rank: 3, label: comfort, cv: C, side: upper, bound: sp_cc_1000, band: 100, mvs: {u1: raise}}
      - {name: warm,   rank: 4, label: comfort, cv: T, side: lower, bound: sp_tc_5,    band: 1,   mvs: {u1: lower, u2: raise}}
      - {name: cool,   rank: 5, label: comfort, cv: T, side: upper, bound: sp_tc_20,   band: 1,   mvs: {u1: raise}}
