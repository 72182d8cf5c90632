#!/usr/bin/env python3
"""Linear model of a VesEndoscope FMU at an operating point, from Python through the FMU.

A small helper over fmpy's model-exchange interface and its directional derivatives
(``fmi2GetDirectionalDerivative``), giving the same model as ``ves linearize``:

    import ves_linear
    model = ves_linear.linearize("VesEndoscope-motion_insertion.fmu", at=5.0,
                                 inputs=["insertion_depth", "roll_angle"],
                                 outputs=["handle_force", "tip_position[1]"],
                                 drive=lambda t: {"insertion_depth": min(0.02 + 0.03 * t, 0.35)})
    model["A"], model["B"], model["C"], model["D"], model["dt"]   # discrete, dt = internal_step
    model["Ac"], model["Bc"]                                       # the ME Jacobians

How (all in the FMU, nothing re-implemented here):

1. Run to the operating point in model exchange with explicit Euler at the FMU's
   ``internal_step`` h, setting the inputs ``drive(t_{k+1})`` before each derivative
   evaluation. The ME derivative is the velocity of one backward-Euler step of h from the
   current state, so x + h dx/dt is exactly that step: this run is ``ves run`` (and the
   co-simulation FMU) at step h, up to rounding.
2. At the state reached, with those inputs held: A_c = d(dx/dt)/dx, B_c = d(dx/dt)/du,
   C = dy/dx, D = dy/du, one directional derivative per state and per input (seeds e_j).
3. The discrete model of a step of h: A = I + h A_c, B = h B_c (exact for this derivative).
   y_k are the outputs of the step from x_k (what co-simulation reports at t_{k+1}): the
   forces of the ME evaluation at x_k as they are; an output the model description declares
   dependent on states only (the pose) is taken at x_{k+1}: C A, C B.

Use a scenario-exact FMU (``ves fmu build --scenario FILE``): its states are exactly the
scenario's (the generic FMU pads to 128 nodes). Model exchange refuses a deformable colon; use
``ves linearize`` for those. Only the quasi-static model.

Command line: ``python scripts/ves_linear.py FMU --at T [--inputs a,b] [--outputs c,d]
--out model.npz`` (inputs held at their start values while running to T).
"""
import argparse
from ctypes import c_double

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model


def linearize(fmu_path, at, inputs, outputs, drive=None, start_values=None):
    """The linear model at time ``at`` (see the module docs). ``drive(t)`` returns a dict of
    input values at t (held at their start values where absent); ``start_values`` sets
    parameters before initialization. Returns a dict of numpy arrays and the names."""
    md = read_model_description(fmu_path)
    var = {v.name: v for v in md.modelVariables}
    for name in list(inputs) + list(outputs):
        if name not in var:
            raise ValueError(f"{fmu_path}: no variable named {name!r}")
    for name in inputs:
        if var[name].causality != "input":
            raise ValueError(f"{name!r} is not an input (causality {var[name].causality})")
    for name in outputs:
        if var[name].causality != "output" or var[name].type != "Real":
            raise ValueError(f"{name!r} is not a Real output")
    # md.derivatives: the der() variables; each one's .derivative is its state variable.
    derivs = [d.variable.valueReference for d in md.derivatives]
    states = [d.variable.derivative for d in md.derivatives]
    state_vrs = [s.valueReference for s in states]
    n = len(states)
    h = float(start_values.get("internal_step")) if start_values and "internal_step" in \
        start_values else float(var["internal_step"].start)
    unzipped = extract(fmu_path)
    fmu = FMU2Model(guid=md.guid, unzipDirectory=unzipped,
                    modelIdentifier=md.modelExchange.modelIdentifier, instanceName="linearize")
    fmu.instantiate()
    try:
        for name, value in (start_values or {}).items():
            v = var[name]
            if v.type == "Real":
                fmu.setReal([v.valueReference], [float(value)])
            elif v.type in ("Integer", "Enumeration"):
                fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                fmu.setBoolean([v.valueReference], [bool(value)])
            else:
                fmu.setString([v.valueReference], [str(value)])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()

        def event_iteration():
            while fmu.newDiscreteStates()[0]:
                pass

        def set_inputs(t):
            if drive is None:
                return
            values = drive(t)
            for name, value in values.items():
                fmu.setReal([var[name].valueReference], [float(value)])

        event_iteration()
        fmu.enterContinuousTimeMode()
        x = (c_double * n)()
        dx = (c_double * n)()
        fmu.getContinuousStates(x, n)
        steps = int(round(at / h))
        for k in range(steps):
            set_inputs((k + 1) * h)
            fmu.getDerivatives(dx, n)
            for i in range(n):
                x[i] += h * dx[i]
            fmu.setTime((k + 1) * h)
            fmu.setContinuousStates(x, n)
            step_event, _ = fmu.completedIntegratorStep()
            if step_event:
                fmu.enterEventMode()
                event_iteration()
                fmu.enterContinuousTimeMode()
        u_vrs = [var[name].valueReference for name in inputs]
        y_vrs = [var[name].valueReference for name in outputs]
        unknowns = derivs + y_vrs
        knowns = state_vrs + u_vrs
        jac = np.zeros((len(unknowns), len(knowns)))
        for j in range(len(knowns)):
            jac[:, j] = fmu.getDirectionalDerivative(unknowns, [knowns[j]], [1.0])
        u0 = np.array(fmu.getReal(u_vrs))
        y0 = np.array(fmu.getReal(y_vrs))
        x0 = np.array(list(x))
        fmu.getDerivatives(dx, n)
        rate = np.array(list(dx))
    finally:
        fmu.terminate()
        fmu.freeInstance()
    ac, bc = jac[:n, :n], jac[:n, n:]
    a, b = np.eye(n) + h * ac, h * bc
    c, d = jac[n:, :n].copy(), jac[n:, n:].copy()
    # An output the model description declares dependent on states only (the pose:
    # tip_position, insertion_depth_actual, ...) is, in model exchange, its value at the
    # current state x_k; after the step (what co-simulation and `ves linearize` report) it is
    # its value at x_{k+1} = x_k + h dx/dt: C ← C A, D ← C B, y0 ← y0 + C h dx/dt (exact for
    # the pose, which is linear in the node positions).
    input_names = {v.name for v in md.modelVariables if v.causality == "input"}
    deps = {o.variable.name: o.dependencies for o in md.outputs}
    for i, name in enumerate(outputs):
        dep = deps.get(name)
        if dep is not None and not any(v.name in input_names for v in dep):
            row = c[i].copy()
            c[i], d[i] = row @ a, row @ b
            y0[i] += row @ (h * rate)
    return {
        "kind": "discrete", "dt": h, "time": steps * h,
        "A": a, "B": b, "C": c, "D": d,
        "Ac": ac, "Bc": bc, "u0": u0, "y0": y0, "x0": x0,
        "inputs": list(inputs), "outputs": list(outputs),
        "states": [s.name for s in states],
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("fmu")
    p.add_argument("--at", type=float, required=True)
    p.add_argument("--inputs", default="insertion_depth,roll_angle")
    p.add_argument("--outputs", default="handle_force,handle_torque,tip_position[1],"
                   "tip_position[2],tip_position[3]")
    p.add_argument("--out", default="model.npz")
    a = p.parse_args()
    m = linearize(a.fmu, a.at, a.inputs.split(","), a.outputs.split(","))
    np.savez(a.out, **{k: np.asarray(v) for k, v in m.items()})
    print(f"{a.out}: {len(m['states'])} states, dt = {m['dt']} s, at t = {m['time']} s")


if __name__ == "__main__":
    main()
