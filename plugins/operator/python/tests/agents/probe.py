"""Agents that show the plugin what they were given."""
import json

# Every context an Echo was given, for the test to read: (agent name, context).
SEEN = []


class Echo:
    """Keeps every context it is given and answers the requests its options
    list, one per poll (the last one again once they run out)."""

    def __init__(self, options, host):
        self.name = host.name
        self.us = options.get("us", [options.get("u", 42.0)])
        self.mode = options.get("mode", "ACTIVE")
        self.polls = 0

    def propose(self, c):
        SEEN.append((self.name, dict(c)))
        u = self.us[min(self.polls, len(self.us) - 1)]
        self.polls += 1
        return {"u": u, "mode": self.mode, "rationale": "fixed"}


class Asks:
    """Sends one request to the backend named in its options and answers
    with the number the reply's text holds."""

    def __init__(self, options, host):
        self.host = host
        self.backend = options.get("backend", "operator")

    def propose(self, c):
        reply = self.host.call_llm(self.backend, {"context": {"y": c["y"]}, "b": 1, "a": [1, 2]})
        if not reply["ok"]:
            raise RuntimeError(reply["reason"] + ": " + reply["error"])
        return {"u": float(json.loads(reply["text"])["u"]), "mode": "ACTIVE", "rationale": reply["text"]}
