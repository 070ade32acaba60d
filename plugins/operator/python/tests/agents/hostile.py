"""Agents that misbehave, one way each, for the plugin's tests."""
import math
import time


class Raises:
    def __init__(self, options, host):
        pass

    def propose(self, c):
        raise ValueError("no answer today")


class ReturnsNan:
    def __init__(self, options, host):
        pass

    def propose(self, c):
        return {"u": math.nan, "mode": "ACTIVE"}


class ReturnsString:
    def __init__(self, options, host):
        pass

    def propose(self, c):
        return "SATURATED"


class MissesKey:
    def __init__(self, options, host):
        pass

    def propose(self, c):
        return {"mode": "IDLE"}


class UnknownMode:
    def __init__(self, options, host):
        pass

    def propose(self, c):
        return {"u": 50.0, "mode": "MAYBE"}


class StringU:
    def __init__(self, options, host):
        pass

    def propose(self, c):
        return {"u": "50", "mode": "ACTIVE"}


class ImportsInPropose:
    def __init__(self, options, host):
        pass

    def propose(self, c):
        import arcmas_no_such_module  # noqa: F401
        return {"u": 0.0, "mode": "IDLE"}


class Slow:
    def __init__(self, options, host):
        self.sleep_s = options.get("sleep_s", 0.2)

    def propose(self, c):
        time.sleep(self.sleep_s)
        return {"u": c["u_idle"], "mode": "IDLE"}


class BadOptions:
    def __init__(self, options, host):
        if "gain" not in options:
            raise KeyError("gain")

    def propose(self, c):
        return {"u": 0.0, "mode": "IDLE"}


class NoPropose:
    def __init__(self, options, host):
        pass
