"""An operator agent that asks an LLM backend through the host.

It sends the poll's context as the request's "context" (which the emulated
stand-in reads) with a short prompt, and maps the answer's regime and
intensity to a request the way the llm operator's Lever A does. Its calls
go through the run's router, so they are recorded in llm/calls.jsonl and
`arcmas replay` answers them from there.
"""
import json


class AskingAgent:
    def __init__(self, options, host):
        self.host = host
        self.backend = options.get("backend", "operator")
        self.max_tokens = int(options.get("max_tokens", 200))

    def propose(self, c):
        request = {
            "messages": [
                {"role": "system", "content": "You defend one constraint of a process. Answer in JSON."},
                {"role": "user", "content": (
                    f"{c['name']}: {c['cv']} = {c['y']} {c['unit']}, limit {c['relation']} {c['sp']}, "
                    f"rule says {c['recommended_mode']} at {c['alpha_pct']} %.")},
            ],
            "schema_name": "operator_output",
            "max_tokens": self.max_tokens,
            "context": c,
        }
        reply = self.host.call_llm(self.backend, request)
        if not reply["ok"]:
            raise RuntimeError(f"backend: {reply['reason']}: {reply['error']}")
        answer = json.loads(reply["text"])
        mode = answer["mode"]
        u_idle, u_saturate = c["u_idle"], c["u_saturate"]
        if mode == "IDLE":
            u = u_idle
        elif mode == "SATURATED":
            u = u_saturate
        else:
            u = u_idle + answer["intensity"] / 100.0 * (u_saturate - u_idle)
        return {"u": u, "mode": mode, "rationale": answer.get("rationale", "")}
