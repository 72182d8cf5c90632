#!/usr/bin/env python3
"""Linear model of a VesEndoscope FMU at an operating point, from Python through the FMU.

A small helper over fmpy's model-exchange interface and its directional derivatives
(``fmi2GetDirectionalDerivative``), giving the continuous-time model of the FMU's rates and
its exact (zero-order-hold) sampling at the internal step:

    import ves_linear
    model = ves_linear.linearize("VesEndoscope-motion_insertion.fmu", at=5.0,
                                 inputs=["insertion_depth", "roll_angle"],
                                 outputs=["handle_force", "tip_position[1]"],
                                 drive=lambda t: {"insertion_depth": min(0.02 + 0.03 * t, 0.35)})
    model["Ac"], model["Bc"], model["Cc"], model["Dc"]   # continuous: dx/dt = Ac x + Bc u
    model["A"], model["B"], model["C"], model["D"], model["dt"]   # discrete, dt = internal_step

How (all in the FMU, nothing re-implemented here):

1. Run to the operating point in model exchange with CVode (fmpy's SUNDIALS binding, rtol
   1e-6: the FMU's rates are stiff, see the README's model-exchange section), the inputs
   ``drive(t_{k+1})`` set at the start of each internal step h and held over it (the target
   a co-simulation step reaches at its end), the friction state accepted at its end.
2. At the state reached, with those inputs held: Ac = d(dx/dt)/dx, Bc = d(dx/dt)/du,
   Cc = dy/dx, Dc = dy/du, one directional derivative per state and per input (seeds e_j).
3. The discrete model at the internal step h is the zero-order-hold sampling of that model
   (exact for the linearized rates with the inputs held over each step; scipy's ``expm`` of
   the augmented matrix): A = e^(h Ac), B = (integral over [0, h] of e^(s Ac) ds) Bc,
   C = Cc, D = Dc (y_k = the outputs at t_k).

This is the model of the model-exchange FMU. ``ves linearize`` linearizes the co-simulation
step (backward Euler at h) instead: in motion mode a step of it reaches the input target
exactly, while the model-exchange handle follows the inputs through the servo of
``[drive] servo_time_constant`` (1 ms), and the step's implicit Euler damps the modes faster
than 1/h (the scope's axial relaxation, ~1e4 1/s) that the sampled rates keep. The two agree
on the slow dynamics (the tip's motion), not on the first step after an input change.

Use a scenario-exact FMU (``ves fmu build --scenario FILE``): its states are exactly the
scenario's (the generic FMU pads to 128 nodes). Model exchange refuses a deformable colon; use
``ves linearize`` for those. Only the quasi-static model.

Command line: ``python scripts/ves_linear.py FMU --at T [--inputs a,b] [--outputs c,d]
--out model.npz`` (inputs held at their start values while running to T).
"""
import argparse
from ctypes import c_double

import numpy as np
import scipy.linalg
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model
from fmpy.sundials import CVodeSolver

# Relative tolerance of the run to the operating point.
RTOL = 1e-6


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

        class Held:
            """fmpy's CVode applies inputs only in its root function: they are set here."""

            def apply(self, _t):
                pass

        solver = CVodeSolver(nx=n, nz=md.numberOfEventIndicators, get_x=fmu.getContinuousStates,
                             set_x=fmu.setContinuousStates, get_dx=fmu.getDerivatives,
                             get_z=fmu.getEventIndicators,
                             get_nominals=fmu.getNominalsOfContinuousStates,
                             set_time=fmu.setTime, input=Held(), startTime=0.0, maxStep=h,
                             relativeTolerance=RTOL, maxNumSteps=100000)
        steps = int(round(at / h))
        time = 0.0
        for k in range(steps):
            set_inputs((k + 1) * h)
            _, _, time = solver.step(time, (k + 1) * h)
            fmu.setTime(time)
            step_event, _ = fmu.completedIntegratorStep()
            if step_event:
                fmu.enterEventMode()
                event_iteration()
                fmu.enterContinuousTimeMode()
                solver.reset(time)
        del solver
        fmu.getContinuousStates(x, n)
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
    cc, dc = jac[n:, :n].copy(), jac[n:, n:].copy()
    # Zero-order hold: the exact sampled model of the linearized rates (inputs held over h).
    m = len(inputs)
    aug = np.zeros((n + m, n + m))
    aug[:n, :n], aug[:n, n:] = h * ac, h * bc
    e = scipy.linalg.expm(aug)
    a, b = e[:n, :n], e[:n, n:]
    c, d = cc, dc
    return {
        "kind": "discrete", "dt": h, "time": steps * h,
        "A": a, "B": b, "C": c, "D": d,
        "Ac": ac, "Bc": bc, "Cc": cc, "Dc": dc, "u0": u0, "y0": y0, "x0": x0,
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
