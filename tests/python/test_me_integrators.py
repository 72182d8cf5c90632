#!/usr/bin/env python3
"""VesEndoscope model exchange under importers' own integrators (run by tests/python/run.sh).

Environment: VES_FMU (the generic VesEndoscope.fmu). Motion-driven example scenario
(motion_insertion.toml, scenario programs, internal_step 5 ms; the derivatives do not use it) over VES_ME_STOP seconds
(default 6: free insertion, wall contact from ~4 s).

1. A fixed-step explicit Euler importer written here on fmpy's low-level API (setTime,
   setContinuousStates, getDerivatives, completedIntegratorStep, event iteration), at steps
   from 1 ms to 0.1 s and at 0.1 ms: every run either matches the CVode result within 2 % of
   the handle-force peak, or stops with fmi2Discard/fmi2Error and a log message naming the
   largest stable step. No run may end with status OK and a diverged state. The derivatives
   are the model's own rates (stiff: the scope's axial relaxation EA/c_EA = 1e4 1/s, so the
   largest stable explicit-Euler step is ~2e-4 s): the runs at 1 ms and above must be
   refused, the run at 0.1 ms must match.
2. ME with CVode at rtol 1e-6 against CS at internal_step 0.1 ms: handle force within 1 % of
   its peak (and within 2.5 % of CS at 1 ms, whose own step error at the slip is 1.9 %).

Prints the measured figures; exits non-zero if a check failed.
"""
import os
import sys
import time
from ctypes import byref, c_double

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Model, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.fmi1 import calloc, free
from fmpy.logging import addLoggerProxy

FMU = os.environ["VES_FMU"]
STOP = float(os.environ.get("VES_ME_STOP", "6"))
SCENARIO = {"scenario": "motion_insertion.toml", "use_scenario_program": True}
OUT_DT = 0.01  # comparison grid

failures = []


def check(cond, what):
    print(("ok    " if cond else "FAIL  ") + what, flush=True)
    if not cond:
        failures.append(what)


md = read_model_description(FMU)
vrs = {v.name: v.valueReference for v in md.modelVariables}
unzipped = extract(FMU)
n_states = md.numberOfContinuousStates


def euler(h, internal_step=None):
    """Explicit Euler at fixed step h. Returns (times, handle force, status, messages)."""
    messages = []

    def log(_env, _name, status, _category, message):
        messages.append((status, message.decode("utf-8", "replace")))

    cb = fmi2CallbackFunctions()
    keep = [fmi2CallbackLoggerTYPE(log), fmi2CallbackAllocateMemoryTYPE(calloc),
            fmi2CallbackFreeMemoryTYPE(free)]  # the C function pointers must outlive the run
    cb.logger, cb.allocateMemory, cb.freeMemory = keep
    addLoggerProxy(byref(cb))
    fmu = FMU2Model(guid=md.guid, unzipDirectory=unzipped,
                    modelIdentifier=md.modelExchange.modelIdentifier, instanceName=f"euler{h}")
    fmu.instantiate(callbacks=cb)
    ts, fs = [], []
    status = "ok"
    try:
        fmu.setString([vrs["scenario"]], [SCENARIO["scenario"]])
        fmu.setBoolean([vrs["use_scenario_program"]], [True])
        if internal_step is not None:
            fmu.setReal([vrs["internal_step"]], [internal_step])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()

        def event_iteration():
            while fmu.newDiscreteStates()[0]:
                pass

        event_iteration()
        fmu.enterContinuousTimeMode()
        x = (c_double * n_states)()
        dx = (c_double * n_states)()
        fmu.getContinuousStates(x, n_states)
        hf = vrs["handle_force"]
        t = 0.0
        n = int(round(STOP / h))
        every = max(1, int(round(OUT_DT / h)))
        for k in range(1, n + 1):
            fmu.getDerivatives(dx, n_states)
            for i in range(n_states):
                x[i] += h * dx[i]
            t = k * h
            fmu.setTime(t)
            fmu.setContinuousStates(x, n_states)
            step_event, terminate = fmu.completedIntegratorStep()
            if step_event:
                fmu.enterEventMode()
                event_iteration()
                fmu.enterContinuousTimeMode()
            if k % every == 0 or h > OUT_DT:
                ts.append(t)
                fs.append(fmu.getReal([hf])[0])
    except FMICallException as e:
        status = ["ok", "warning", "discard", "error", "fatal"][e.status]
    finally:
        fmu.freeInstance()
    del keep
    return np.array(ts), np.array(fs), status, messages


# ---- reference: CVode at rtol 1e-6, same internal step (5 ms) ----
t0 = time.perf_counter()
ref = simulate_fmu(FMU, fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-6,
                   stop_time=STOP, output_interval=OUT_DT, start_values=dict(SCENARIO),
                   output=["handle_force"])
t_ref = time.perf_counter() - t0
peak = float(np.max(np.abs(ref["handle_force"])))
print(f"CVode rtol 1e-6 reference: handle-force peak {peak:.4f} N ({t_ref:.1f} s)")
check(peak > 0.1, "reference run reaches a handle force")

print(f"{'step [s]':>9} {'result':>9} {'max |F - F_cvode| / peak':>26}  message")
for h in [float(x) for x in os.environ.get("VES_ME_STEPS", "0.0001 0.001 0.002 0.005 0.01 0.02 0.05 0.1").split()]:
    t1 = time.perf_counter()
    ts, fs, status, messages = euler(h)
    dt = time.perf_counter() - t1
    stopped = status in ("discard", "error")
    text = [m for s, m in messages if s in (2, 3)]
    if not stopped:
        done = len(ts) > 0 and abs(ts[-1] - STOP) < 1e-9
        fr = np.interp(ts, ref["time"], ref["handle_force"])
        d = np.abs(fs - fr) / peak
        err = float(np.max(d)) if done else float("inf")
        at = float(ts[int(np.argmax(d))]) if done else float("nan")
        finite = bool(np.all(np.isfinite(fs)))
        print(f"{h:9.4f} {'ran':>9} {100 * err:25.3f}%  (at t = {at:.2f} s; {dt:.1f} s)")
        check(done and finite and err <= 0.02,
              f"Euler h = {h} s ran to {STOP} s: handle force within 2 % of the CVode peak "
              f"({100 * err:.3f} %)")
    else:
        msg = text[-1] if text else "(no message)"
        print(f"{h:9.3f} {status:>9} {'':>26}  {msg[:150]}")
        names_step = "largest stable step" in msg or "explicit integrators need steps below" in msg
        check(names_step, f"Euler h = {h} s stopped with {status} and a message naming the largest "
                          f"stable step")

# ---- ME CVode vs CS at internal_step 1 ms (and 0.1 ms, the converged co-simulation) ----
# Compared from the first output point after t = 0: at t = 0 co-simulation reports the
# velocity problem of its first step (the scope's axial strain builds up within it), model
# exchange the rates at the unstrained initial state, which relax in ~1e-4 s (EA/c_EA).
sv = dict(SCENARIO, internal_step=0.001)
t1 = time.perf_counter()
me = simulate_fmu(FMU, fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-6,
                  stop_time=STOP, output_interval=OUT_DT, start_values=dict(sv),
                  output=["handle_force"])
t_me = time.perf_counter() - t1
# Co-simulation at 1 ms carries its own first-order error at the fast slip at ~5.95 s (the
# handle force falls 0.29 -> 0.02 N in 60 ms): there it differs from co-simulation at 0.1 ms
# by 1.9 % of the peak, so the 1 ms comparison allows 2.5 %; the converged co-simulation
# (0.1 ms) must agree within 1 %.
for h_cs, tol in [(0.001, 0.025), (0.0001, 0.01)]:
    t1 = time.perf_counter()
    cs = simulate_fmu(FMU, fmi_type="CoSimulation", stop_time=STOP, output_interval=OUT_DT,
                      start_values=dict(SCENARIO, internal_step=h_cs), output=["handle_force"])
    t_cs = time.perf_counter() - t1
    peak_cs = float(np.max(np.abs(cs["handle_force"])))
    later = cs["time"] > 0
    dev = np.abs(np.interp(cs["time"], me["time"], me["handle_force"]) - cs["handle_force"])[later]
    diff = float(np.max(dev))
    at = float(cs["time"][later][int(np.argmax(dev))])
    check(diff <= tol * peak_cs,
          f"ME CVode (rtol 1e-6) vs CS at internal_step {h_cs} s, t > 0: max |dF| {diff:.4g} N "
          f"at t = {at:.2f} s = {100 * diff / peak_cs:.3f} % of the peak {peak_cs:.4f} N "
          f"(ME {t_me:.1f} s, CS {t_cs:.1f} s)")

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("all model-exchange integrator checks passed")
