"""A module whose own import fails: it needs a module that is not there."""
import arcmas_missing_dependency  # noqa: F401


class Agent:
    def __init__(self, options, host):
        pass

    def propose(self, c):
        return {"u": 0.0, "mode": "IDLE"}
