"""The metric set of controller studies on VesRigSystem runs (README "Controller design").

Every metric is computed from the recorded connectors of one system run at the communication
step h, over the samples from the first one with the motors enabled (`Controller.enabled`)
to the end. Column names are fmpy's (`Element.variable`).
"""
import csv
import math

import numpy as np
from scipy import signal

# Frequency band and coherence threshold of the transparency estimate.
TRANSPARENCY_BAND_HZ = (0.5, 50.0)
COHERENCE_MIN = 0.9
WATCHDOG_CODES = (1, 2)  # VesController's rig-frame and physics watchdogs


def _col(res, name):
    return np.asarray(res[name], dtype=float)


def impedance(force, velocity, excitation, h, nperseg):
    """Force/velocity over frequency as the response to the hand's motion: the instrumental-
    variable estimate S_uF / S_uv (Welch cross spectra with the hand's velocity u), so that
    motion the rig itself makes (servo, sensor noise) does not count as the hand's; and the
    lower of the coherences of (u, F) and (u, v)."""
    kw = dict(fs=1 / h, nperseg=nperseg)
    f, puf = signal.csd(excitation, force, **kw)
    _, puv = signal.csd(excitation, velocity, **kw)
    _, c_f = signal.coherence(excitation, force, **kw)
    _, c_v = signal.coherence(excitation, velocity, **kw)
    with np.errstate(divide="ignore", invalid="ignore"):
        return f, puf / puv, np.minimum(c_f, c_v)


def compute(res, h, margins, hand_velocity):
    """The metrics of one run as an ordered dict; `margins` = (gain margin dB, phase margin
    deg, crossover Hz) of the controller's position loop, and optionally the outer loop's;
    `hand_velocity(t)` the hand script's insertion velocity (the excitation of the
    transparency estimate)."""
    en = np.asarray(res["Controller.enabled"]).astype(bool)
    if not en.any():
        raise ValueError("the motors never enabled")
    k0 = int(np.argmax(en))
    t = np.asarray(res["time"], dtype=float)[k0:]
    f_hand = _col(res, "Rig.hand_applied_force")[k0:]
    f_model = _col(res, "Endoscope.thrust_force")[k0:]
    x_rig = _col(res, "Rig.scope_depth")[k0:]
    v_rig = _col(res, "Rig.scope_velocity")[k0:]
    x_model = _col(res, "Endoscope.insertion_depth_actual")[k0:]
    # The position the rig should render: the model's advance since the motors enabled.
    x_ref = x_rig[0] + (x_model - x_model[0])
    e_f = f_hand - f_model
    e_x = x_rig - x_ref
    power = f_hand * v_rig
    energy = np.cumsum(power) * h
    nper = min(1024, len(t))
    u = hand_velocity(t)
    fz, z_r, c_r = impedance(f_hand, v_rig, u, h, nper)
    v_model = np.gradient(x_model, h)
    _, z_m, c_m = impedance(f_model, v_model, u, h, nper)
    band = (fz >= TRANSPARENCY_BAND_HZ[0]) & (fz <= TRANSPARENCY_BAND_HZ[1]) & (c_r >= COHERENCE_MIN) \
        & (c_m >= COHERENCE_MIN)
    with np.errstate(divide="ignore", invalid="ignore"):
        z_err = np.abs(z_r - z_m) / np.abs(z_m)
    fault = np.asarray(res["Controller.fault"]).astype(int) if "Controller.fault" in res.dtype.names else None
    m = {}
    m["t_enable_s"] = float(t[0])
    m["force_error_rms_n"] = float(np.sqrt(np.mean(e_f ** 2)))
    m["force_error_max_n"] = float(np.max(np.abs(e_f)))
    m["position_error_rms_m"] = float(np.sqrt(np.mean(e_x ** 2)))
    m["position_error_max_m"] = float(np.max(np.abs(e_x)))
    m["passivity_min_energy_j"] = float(np.min(np.concatenate([[0.0], energy])))
    m["passivity_dissipated_fraction"] = float(energy[-1] / (np.sum(np.abs(power)) * h))
    m["transparency_points"] = int(np.sum(band))
    m["transparency_error_median"] = float(np.median(z_err[band])) if band.any() else float("nan")
    m["transparency_error_max"] = float(np.max(z_err[band])) if band.any() else float("nan")
    m["transparency_lowest_hz"] = float(fz[band][0]) if band.any() else float("nan")
    m["transparency_error_lowest"] = float(z_err[band][0]) if band.any() else float("nan")
    m["gain_margin_db"], m["phase_margin_deg"], m["crossover_hz"] = margins[:3]
    if len(margins) > 3:
        m["outer_gain_margin_db"], m["outer_phase_margin_deg"], m["outer_crossover_hz"] = margins[3:6]
    else:
        m["outer_gain_margin_db"] = m["outer_phase_margin_deg"] = m["outer_crossover_hz"] = float("nan")
    m["peak_voltage_linear_v"] = float(np.max(np.abs(_col(res, "Controller.motor_voltage[1]"))))
    m["peak_voltage_rotary_v"] = float(np.max(np.abs(_col(res, "Controller.motor_voltage[2]"))))
    if fault is None:
        m["fault_events"] = m["watchdog_events"] = -1
        m["fault_codes"] = "n/a"
    else:
        starts = np.where((fault[1:] != 0) & (fault[:-1] == 0))[0] + 1
        starts = np.concatenate([[0], starts]) if fault[0] != 0 else starts
        codes = [int(fault[i]) for i in starts]
        m["fault_events"] = len(codes)
        m["watchdog_events"] = sum(c in WATCHDOG_CODES for c in codes)
        m["fault_codes"] = " ".join(map(str, codes)) or "none"
    curves = dict(t=t, e_f=e_f, e_x=e_x, energy=energy, x_rig=x_rig, x_ref=x_ref, f_hand=f_hand,
                  f_model=f_model, v1=_col(res, "Controller.motor_voltage[1]")[k0:], fz=fz, z_err=z_err,
                  band=band)
    return m, curves


def write_csv(path, rows):
    """rows: [(controller name, metrics dict)] -> one row per controller."""
    keys = list(rows[0][1])
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["controller"] + keys)
        for name, m in rows:
            w.writerow([name] + [m[k] if not isinstance(m[k], float) else f"{m[k]:.6g}" for k in keys])


def table(rows):
    """The metrics as aligned text, one column per controller."""
    keys = list(rows[0][1])
    w = max(len(k) for k in keys)
    out = [f"{'metric':<{w}}  " + "  ".join(f"{n:>16}" for n, _ in rows)]
    for k in keys:
        vals = []
        for _, m in rows:
            v = m[k]
            vals.append(f"{v:>16.6g}" if isinstance(v, float) and math.isfinite(v) else f"{str(v):>16}")
        out.append(f"{k:<{w}}  " + "  ".join(vals))
    return "\n".join(out)
