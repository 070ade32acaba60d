"""The shipped rule operator's banded law, written in Python.

With the python operator's own shaping (clip, slew against the previous
proposal, clip) this agent proposes what a `rule` agent proposes, bit for
bit: the expressions below are those of rule_law.hpp, in the same order, on
the same doubles (a Python float is an IEEE double; min and max pick the
same operand as std::min and std::max).
"""


class RuleAgent:
    def __init__(self, options, host):
        self.host = host

    def propose(self, c):
        y, sp, pb = c["y"], c["sp"], c["pb"]
        u_idle, u_saturate = c["u_idle"], c["u_saturate"]
        # Positive on the unsafe side of the setpoint.
        v = y - sp if c["constraint"] == "upper" else sp - y
        half = pb / 2.0
        if v < -half:
            mode = "IDLE"
        elif v > half:
            mode = "SATURATED"
        else:
            mode = "ACTIVE"
        alpha = min(max((v + pb / 2.0) / pb, 0.0), 1.0)
        u = u_idle + alpha * (u_saturate - u_idle)
        return {"u": u, "mode": mode, "rationale": f"{mode.lower()} at v = {v:.3g}"}
