"""Design of the PyAdmittance controller with the Python Control Systems Library (`control`).

The loop designed here is the rig's insertion (and roll) position loop in model mode: the
roller force u commanded by the controller moves the scope, which the trainee's hand holds
through its grip (rig.toml [hand]: a spring-damper to the hand's position); the encoder reads
the scope's position. Linear model of one axis (rig.toml values, no roller slip):

    P(s) = 1 / (tau_e s + 1) * 1 / (m s^2 + (b_hand + b_motor) s + k_hand)

with m the scope's mass plus the reflected inertias of rollers and motor, b_motor the motor's
reflected viscous friction, tau_e = L/R the motor's electrical time constant (the volts are
computed from the force command with back-EMF compensation, so the current follows the
command with that lag). In VesRigSystem.ssp every connection is one communication step late
(fmpy's and ecospy's Jacobi master): a command computed from the sample at t_k acts over
[t_k+1, t_k+2], so the discrete loop is C(z) z^-1 P_zoh(z) at h = 1 ms.

The controller is a PID on the position error with the derivative on a 40 Hz filtered
difference: C(z) = kp + ki h / (1 - z^-1) + kd F(z) (1 - z^-1) / h. The gains are those of
a grid over (kp, kd), with ki = kp * omega_i, with the highest kp (servo stiffness) among
those with a phase margin of at least `PM_TARGET` and a gain margin of at least `GM_TARGET`
(control's stability_margins on the loop's frequency response).

The endoscope: with the linear model of `ves linearize` (thrust_force -> insertion_depth_actual
of the force-driven endoscope, `--out model.json`), `outer_loop_margins` evaluates the outer
loop the hand closes through the rig, the controller and the endoscope's admittance. Without
one (the lead's `ves linearize` has not landed on this branch), it is reported as n/a.
"""
import json
import math
import tomllib

import control
import numpy as np

PM_TARGET = 60.0  # deg
GM_TARGET = 10.0  # dB


def rig_constants(rig_toml=None):
    """The rig quantities the controller and the design need, from a rig.toml (defaults of
    RigConfig where a field is absent: the file in device-bridge/ lists every default)."""
    with open(rig_toml, "rb") as f:
        cfg = tomllib.load(f)
    sc, ro, mo, en, fs, ha, sv, sa = (cfg[k] for k in
                                     ["scope", "rollers", "motors", "encoders", "force_sensor", "hand",
                                      "servo", "safety"])
    a = math.radians(ro["axis_angle_deg"])
    rs = sc["diameter_m"] / 2
    rho = ro["radius_m"]
    lin, rot = mo["linear"], mo["rotary"]
    # d(motor speed)/d(scope rate) (device-bridge roller.rs Kinematics::motor_jacobian)
    j = [lin["gear_ratio"] * math.cos(a) / rho, rot["gear_ratio"] * math.sin(a) * rs / rho]
    traction = 2 * ro["static_friction_coeff"] * ro["preload_n"]
    return {
        "cfg": cfg,
        "motor_jacobian": j,
        "motors": [lin, rot],
        "encoder_m_per_count": 2 * math.pi * en["insertion_wheel_radius_m"] / en["insertion_counts_per_rev"],
        # roll: the wheel rolls on the scope's surface
        "encoder_rad_per_count": 2 * math.pi * en["roll_wheel_radius_m"] / en["roll_counts_per_rev"] / rs,
        "force_n_per_count": fs["calibration"][0][0],
        "torque_nm_per_count": fs["calibration"][3][3],
        # axis masses: scope + 4 rollers + motor, reflected to the scope coordinate
        "mass": [sc["mass_kg"] + 4 * ro["inertia_kg_m2"] * (math.cos(a) / rho) ** 2 + lin["rotor_inertia_kg_m2"] * j[0] ** 2,
                 sc["roll_inertia_kg_m2"] + 4 * ro["inertia_kg_m2"] * (math.sin(a) * rs / rho) ** 2
                 + rot["rotor_inertia_kg_m2"] * j[1] ** 2],
        "motor_damping": [lin["viscous_friction_nm_s_per_rad"] * j[0] ** 2,
                          rot["viscous_friction_nm_s_per_rad"] * j[1] ** 2],
        "tau_e": [lin["inductance_h"] / lin["resistance_ohm"], rot["inductance_h"] / rot["resistance_ohm"]],
        "hand": [(ha["stiffness_n_per_m"], ha["damping_n_s_per_m"]),
                 (ha["roll_stiffness_nm_per_rad"], ha["roll_damping_nm_s_per_rad"])],
        "output_limit": [sv["traction_fraction"] * traction * math.cos(a),
                         sv["traction_fraction"] * traction * math.sin(a) * rs],
        "error_limit": [sv["max_position_error_m"], sv["max_roll_error_rad"]],
        "velocity_filter_hz": sv["velocity_filter_hz"],
        "force_filter_hz": sv["force_filter_hz"],
        "tare_samples": sa["tare_samples"],
        "max_speed_m_s": sa["max_speed_m_s"],
        "max_roll_rate_rad_s": sa["max_roll_rate_rad_s"],
        # VesController's gains (rig.toml [servo]), for the same margins
        "ves_gains": [dict(kp=sv["kp_n_per_m"], ki=sv["ki_n_per_m_s"], kd=sv["kd_n_s_per_m"]),
                      dict(kp=sv["kp_nm_per_rad"], ki=sv["ki_nm_per_rad_s"], kd=sv["kd_nm_s_per_rad"])],
    }


def plant(rc, axis, h):
    """Discrete loop plant of one axis at step h: ZOH of P(s) with the one-step delay of the
    Jacobi master (force command -> measured position)."""
    k, b = rc["hand"][axis]
    m, bm, te = rc["mass"][axis], rc["motor_damping"][axis], rc["tau_e"][axis]
    p = control.tf([1.0], [te, 1.0]) * control.tf([1.0], [m, b + bm, k])
    pd = control.sample_system(p, h, method="zoh")
    return pd * control.tf([1.0], [1.0, 0.0], h)


def pid(g, h, f_hz):
    """The controller's PID (derivative on the filtered difference) as a discrete TF."""
    al = 1.0 - math.exp(-2 * math.pi * f_hz * h)
    z = control.tf([1.0, 0.0], [1.0], h)
    filt = al * z / (z - (1 - al))
    return g["kp"] + g["ki"] * h * z / (z - 1) + g["kd"] * filt * (z - 1) / (h * z)


def _margins(L_frd):
    gm, pm, _, wc = control.stability_margins(L_frd)[:4]
    gm_db = 20 * math.log10(gm) if np.isfinite(gm) and gm > 0 else float("inf")
    return gm_db, float(pm), float(wc) / (2 * math.pi)


def freqs(h):
    """Frequency grid [Hz] of the margins: 0.05 Hz to just below the Nyquist rate of step h."""
    return np.geomspace(0.05, 0.499 / h, 400)


def loop(rc, axis, g, h):
    """The discrete position loop C(z) z^-1 P_zoh(z) with gains g."""
    return pid(g, h, rc["velocity_filter_hz"]) * plant(rc, axis, h)


def margins(rc, axis, g, h, plant_resp=None):
    """(gain margin dB, phase margin deg, crossover Hz) of the position loop with gains g,
    from its frequency response (control.frd) on freqs(h) (400 points: the margins agree with
    a 3000-point grid to 1e-6)."""
    w = 2 * math.pi * freqs(h)
    z = np.exp(1j * w * h)
    if plant_resp is None:
        plant_resp = plant(rc, axis, h)(z)
    return _margins(control.frd(pid(g, h, rc["velocity_filter_hz"])(z) * plant_resp, w))


def design_axis(rc, axis, h, omega_i=2 * math.pi * 2.0):
    """The stiffest position loop that meets the margins: a grid over (kp, kd) with
    ki = kp * omega_i; of the gains with PM >= PM_TARGET and GM >= GM_TARGET, the one with the
    highest kp (the servo stiffness that holds the scope at the model's position against the
    hand's grip)."""
    k_hand, _ = rc["hand"][axis]
    m = rc["mass"][axis]
    pr = plant(rc, axis, h)(np.exp(2j * math.pi * freqs(h) * h))
    best = None
    for kp in np.geomspace(0.3 * k_hand, 30 * k_hand, 20):
        w0 = math.sqrt(kp / m)
        for kd in np.geomspace(0.2 * m * w0, 4 * m * w0, 12):
            g = dict(kp=float(kp), ki=float(kp * omega_i), kd=float(kd))
            gm, pm, fc = margins(rc, axis, g, h, pr)
            if pm >= PM_TARGET and gm >= GM_TARGET and np.isfinite(fc):
                if best is None or kp > best[0]["kp"]:
                    best = (g, dict(gm_db=gm, pm_deg=pm, fc_hz=fc))
    if best is None:
        raise RuntimeError(f"no gains meet PM >= {PM_TARGET} deg and GM >= {GM_TARGET} dB on axis {axis}")
    return best


def load_linear_model(path):
    """A `ves linearize --out model.json` model as a discrete control.StateSpace (deviations
    from the operating point), with its input and output names."""
    with open(path) as f:
        m = json.load(f)
    if m.get("kind") != "discrete":
        raise ValueError(f"{path}: kind {m.get('kind')!r}, expected 'discrete'")
    ss = control.ss(np.array(m["A"]), np.array(m["B"]), np.array(m["C"]), np.array(m["D"]), m["dt"])
    return ss, [i["name"] for i in m["inputs"]], [o["name"] for o in m["outputs"]], m


def outer_loop_margins(rc, g, h, model_path):
    """Outer loop of model mode: a hand position deviation makes a grip force (k + b s), the
    controller passes it to the endoscope, whose depth response (its linear model
    thrust_force -> insertion_depth_actual) the inner loop T(z) renders, which moves the scope
    against the grip. Returns (gain margin dB, phase margin deg, crossover Hz) of
    L = (k + b s) Y_e T, evaluated on a frequency grid below the model's Nyquist rate."""
    ss, ins, outs, _ = load_linear_model(model_path)
    if "thrust_force" not in ins or "insertion_depth_actual" not in outs:
        raise ValueError(f"{model_path}: needs input thrust_force and output insertion_depth_actual "
                         f"(has inputs {ins}, outputs {outs})")
    ye = ss[outs.index("insertion_depth_actual"), ins.index("thrust_force")]
    k, b = rc["hand"][0]
    T = control.feedback(loop(rc, 0, g, h), 1)
    w = 2 * math.pi * freqs(max(h, ss.dt))
    resp = (k + 1j * w * b) * ye(np.exp(1j * w * ss.dt)) * T(np.exp(1j * w * h))
    return _margins(control.frd(resp, w))


def design(rig_toml, h, out_json):
    """Design both axes, write gains.json (the FMU's resource) and return it."""
    rc = rig_constants(rig_toml)
    res = {"step": h}
    for axis, name in enumerate(["insertion", "roll"]):
        g, mg = design_axis(rc, axis, h)
        res[name] = dict(g, integral_limit=rc["cfg"]["servo"]["integral_limit_n" if axis == 0 else "integral_limit_nm"],
                         output_limit=rc["output_limit"][axis], error_limit=rc["error_limit"][axis],
                         velocity_filter_hz=rc["velocity_filter_hz"], margins=mg)
    for k in ["motor_jacobian", "encoder_m_per_count", "encoder_rad_per_count", "force_n_per_count",
              "torque_nm_per_count", "force_filter_hz", "tare_samples", "max_speed_m_s", "max_roll_rate_rad_s"]:
        res[k] = rc[k]
    res["motors"] = [{k: m[k] for k in ["resistance_ohm", "torque_constant_nm_per_a", "back_emf_v_s_per_rad",
                                        "max_voltage_v"]} for m in rc["motors"]]
    with open(out_json, "w") as f:
        json.dump(res, f, indent=1)
    return res, rc
