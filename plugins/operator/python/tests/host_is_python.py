"""Load the python operator into a python3 process through its C ABI with
ctypes, as a Python host of the engine would, and poll it once: the plugin
must use this process's interpreter (the agent's module is then the one this
script imports), not start another.

    host_is_python.py PLUGIN.so AGENTS_DIR
"""
import ctypes as C
import json
import sys

so, agents = sys.argv[1], sys.argv[2]
lib = C.CDLL(so, mode=C.RTLD_LOCAL)
LOG = C.CFUNCTYPE(None, C.c_void_p, C.c_int32, C.c_char_p)
PERR = C.CFUNCTYPE(None, C.c_void_p, C.c_char_p, C.c_char_p)
class Host(C.Structure):
    _fields_ = [("struct_size", C.c_uint32), ("ctx", C.c_void_p), ("log", LOG), ("param_error", PERR),
                ("call_llm", C.c_void_p), ("call_llm2", C.c_void_p)]
logs = []
log = LOG(lambda ctx, lvl, m: logs.append(m.decode()))
perr = PERR(lambda ctx, k, m: logs.append(("param", k.decode(), m.decode())))
host = Host(C.sizeof(Host), None, log, perr, None, None)
CREATE = C.CFUNCTYPE(C.c_void_p, C.POINTER(Host), C.c_char_p, C.c_char_p)
class Desc(C.Structure):
    _fields_ = [("abi_version", C.c_uint32), ("struct_size", C.c_uint32), ("kind", C.c_uint32),
                ("name", C.c_char_p), ("version", C.c_char_p), ("param_schema", C.c_char_p),
                ("create", CREATE), ("destroy", C.c_void_p), ("last_error", C.c_void_p),
                ("vtable", C.c_void_p), ("vtable_size", C.c_uint32)]
class Obs(C.Structure):
    _fields_ = [("t_us", C.c_int64), ("signals", C.POINTER(C.c_double)), ("n_signals", C.c_size_t)]
class Prop(C.Structure):
    _fields_ = [("u", C.c_double), ("mode", C.c_int32), ("mode_name", C.c_char_p)]
PROPOSE = C.CFUNCTYPE(C.c_int32, C.c_void_p, C.POINTER(Obs), C.POINTER(Prop))
class VT(C.Structure):
    _fields_ = [("describe", C.c_void_p), ("propose", PROPOSE)]
lib.arcmas_plugin_entry.restype = C.POINTER(Desc)
d = lib.arcmas_plugin_entry().contents
params = {"module": "probe", "class": "Echo", "cv": "T", "sp": 5.0, "constraint": "lower", "u_idle": 100.0,
          "u_saturate": 0.0, "pb": 1.0, "rate_max": 10.0, "options": {"u": 33.0}}
ctx = {"name": "in_python", "mv": "u1", "signals": ["T"], "signal_info": {"T": {"unit": "", "format": ".2f"}},
       "mv_info": {"u1": {"unit": "%", "format": ".1f", "min": 0.0, "max": 100.0}}, "period_s": 60.0,
       "sample_period_s": 2.0, "initial_u": 50.0, "seed": 1, "prompts": {}, "dir": agents}
inst = d.create(C.byref(host), json.dumps(params).encode(), json.dumps(ctx).encode())
assert inst, logs
vt = C.cast(d.vtable, C.POINTER(VT)).contents
sig = (C.c_double * 1)(5.2)
p = Prop()
rc = vt.propose(inst, C.byref(Obs(0, sig, 1)), C.byref(p))
import probe  # the very module the plugin imported: the same interpreter
print("rc", rc, "u", p.u, "mode", p.mode_name, "seen by this interpreter:", len(probe.SEEN), probe.SEEN[0][0])
assert rc == 0 and p.u == 33.0 and probe.SEEN[0][0] == "in_python"
print("ok: the plugin used the host's interpreter")
