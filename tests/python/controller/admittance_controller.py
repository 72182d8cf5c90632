"""PyAdmittance: an external controller for the controller slot of VesRigSystem.ssp, written in
Python and packaged as a co-simulation FMU with pythonfmu (`pythonfmu build -f
admittance_controller.py gains.json`; tests/python/test_controller.py does it).

It is a model-mode (admittance) controller, like VesController's mode 4, but designed
separately (tests/python/controller/design.py): the measured hand load goes to the
force-driven endoscope, whose pose is the position the rollers must render; a PID position
loop with the gains of `gains.json` (chosen with the Python Control Systems Library for a
phase margin on the linear rig model) turns the position error into a roller force, and the
force into motor volts through the rig's statics and the DC motor law V = R tau / k_t + k_e w.

Slot variables (see `ves fmu slot`): inputs encoder_counts[1..2], force_raw[1..6],
model_depth, model_roll; outputs motor_voltage[1..2], enabled, thrust_force, twist_torque,
insertion_depth, roll_angle, fault.

Start-up, as the rig expects: the first sample zeroes the encoders, the next `tare_samples`
samples (motors off, hand still) tare the force sensor; then the motors are enabled and the
model pose is latched to the measured one (no jump). Faults latch and switch the motors off:
3 = insertion speed over the limit, 4 = roll rate over the limit, 7 = non-finite command
(the codes of VesController's `fault`).

Everything the controller knows about the rig (encoder scale, force calibration, kinematics,
motor constants, limits) comes from gains.json, which design.py writes from the rig
configuration.
"""
import json
import math
import os

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real


class _Axis:
    """One axis: latched model offset, reference-rate estimate, velocity filter, PID."""

    def __init__(self, g, h):
        self.kp, self.ki, self.kd = g["kp"], g["ki"], g["kd"]
        self.i_lim, self.u_max, self.e_max = g["integral_limit"], g["output_limit"], g["error_limit"]
        self.alpha = 1.0 - math.exp(-2.0 * math.pi * g["velocity_filter_hz"] * h)
        self.reset()

    def reset(self):
        self.offset = None
        self.x_prev = None
        self.ref_prev = None
        self.v = 0.0
        self.v_ref = 0.0
        self.integ = 0.0

    def measure(self, x, h):
        if self.x_prev is not None:
            self.v += self.alpha * ((x - self.x_prev) / h - self.v)
        self.x_prev = x

    def command(self, x, model, h):
        if self.offset is None:
            self.offset = x - model
        ref = model + self.offset
        if self.ref_prev is not None:
            self.v_ref += self.alpha * ((ref - self.ref_prev) / h - self.v_ref)
        self.ref_prev = ref
        e = max(-self.e_max, min(self.e_max, ref - x))
        u = self.kp * e + self.integ + self.kd * (self.v_ref - self.v)
        if abs(u) < self.u_max or (u > 0) != (e > 0):
            self.integ = max(-self.i_lim, min(self.i_lim, self.integ + self.ki * e * h))
        u = self.kp * e + self.integ + self.kd * (self.v_ref - self.v)
        return max(-self.u_max, min(self.u_max, u))


class PyAdmittance(Fmi2Slave):
    author = "VES project"
    description = ("Model-mode (admittance) controller for the VesRigSystem controller slot, designed "
                   "with the Python Control Systems Library (tests/python/controller/design.py)")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        path = os.path.join(self.resources, "gains.json") if self.resources else None
        with open(path) as f:
            self.cfg = json.load(f)
        self.encoder_counts = [0, 0]
        self.force_raw = [0] * 6
        self.model_depth = 0.0
        self.model_roll = 0.0
        self.motor_voltage = [0.0, 0.0]
        self.enabled = False
        self.thrust_force = 0.0
        self.twist_torque = 0.0
        self.insertion_depth = 0.0
        self.roll_angle = 0.0
        self.fault = 0
        self._reset_state()
        I, C = Fmi2Causality.input, Fmi2Causality.output
        for i in range(2):
            self.register_variable(Integer(
                f"encoder_counts[{i + 1}]", causality=I, variability=Fmi2Variability.discrete,
                description=("insertion" if i == 0 else "roll") + " encoder counts",
                getter=lambda i=i: self.encoder_counts[i],
                setter=lambda v, i=i: self.encoder_counts.__setitem__(i, int(v))))
        for i in range(6):
            self.register_variable(Integer(
                f"force_raw[{i + 1}]", causality=I, variability=Fmi2Variability.discrete,
                description="raw force-sensor channel " + ["Fx", "Fy", "Fz", "Mx", "My", "Mz"][i],
                getter=lambda i=i: self.force_raw[i],
                setter=lambda v, i=i: self.force_raw.__setitem__(i, int(v))))
        self.register_variable(Real("model_depth", causality=I, variability=Fmi2Variability.continuous,
                                    description="endoscope insertion depth [m]"))
        self.register_variable(Real("model_roll", causality=I, variability=Fmi2Variability.continuous,
                                    description="endoscope roll angle [rad]"))
        for i in range(2):
            self.register_variable(Real(
                f"motor_voltage[{i + 1}]", causality=C, variability=Fmi2Variability.continuous,
                description=("linear" if i == 0 else "rotary") + " motor voltage [V]",
                getter=lambda i=i: self.motor_voltage[i]))
        self.register_variable(Boolean("enabled", causality=C, variability=Fmi2Variability.discrete,
                                       description="motors enabled"))
        for n, d in [("thrust_force", "measured hand push [N]"), ("twist_torque", "measured hand twist [N.m]"),
                     ("insertion_depth", "measured insertion depth [m]"), ("roll_angle", "measured roll [rad]")]:
            self.register_variable(Real(n, causality=C, variability=Fmi2Variability.continuous, description=d))
        self.register_variable(Integer("fault", causality=C, variability=Fmi2Variability.discrete,
                                       description="latched fault: 0 none, 3 over-speed, 4 over roll rate, "
                                                   "7 non-finite command"))

    def _reset_state(self):
        c = self.cfg
        self.phase = "zero"
        self.zero = [0, 0]
        self.tare = [0.0, 0.0]
        self.n_tare = 0
        self.offset = [0.0, 0.0]
        self.load = [0.0, 0.0]
        self.t_last = None
        self.axes = None
        self.beta = 1.0 - math.exp(-2.0 * math.pi * c["force_filter_hz"] * c["step"])

    def enter_initialization_mode(self):
        self._reset_state()

    def do_step(self, current_time, step_size):
        c = self.cfg
        h = step_size
        if self.axes is None:
            self.axes = [_Axis(c["insertion"], h), _Axis(c["roll"], h)]
        x = (self.encoder_counts[0] - self.zero[0]) * c["encoder_m_per_count"]
        th = (self.encoder_counts[1] - self.zero[1]) * c["encoder_rad_per_count"]
        raw = [self.force_raw[0], self.force_raw[3]]
        if self.phase == "zero":
            self.zero = list(self.encoder_counts)
            x = th = 0.0
            self.phase = "tare"
        elif self.phase == "tare":
            self.tare = [s + r for s, r in zip(self.tare, raw)]
            self.n_tare += 1
            if self.n_tare >= c["tare_samples"]:
                self.offset = [s / self.n_tare for s in self.tare]
                self.phase = "run"
        if self.phase == "run":
            load = [c["force_n_per_count"] * (raw[0] - self.offset[0]),
                    c["torque_nm_per_count"] * (raw[1] - self.offset[1])]
            self.load = [l0 + self.beta * (l - l0) for l0, l in zip(self.load, load)]
        for a, q in zip(self.axes, (x, th)):
            a.measure(q, h)
        if self.fault == 0 and self.phase == "run":
            if abs(self.axes[0].v) > c["max_speed_m_s"]:
                self.fault = 3
            elif abs(self.axes[1].v) > c["max_roll_rate_rad_s"]:
                self.fault = 4
        volts = [0.0, 0.0]
        run = self.phase == "run" and self.fault == 0
        if run:
            u = [self.axes[0].command(x, self.model_depth, h), self.axes[1].command(th, self.model_roll, h)]
            j = c["motor_jacobian"]
            for i, m in enumerate(c["motors"]):
                tau = u[i] / j[i]
                w = j[i] * self.axes[i].v
                volts[i] = m["resistance_ohm"] * tau / m["torque_constant_nm_per_a"] + m["back_emf_v_s_per_rad"] * w
                volts[i] = max(-m["max_voltage_v"], min(m["max_voltage_v"], volts[i]))
            if not all(math.isfinite(v) for v in volts):
                self.fault, volts, run = 7, [0.0, 0.0], False
        self.motor_voltage = volts
        self.enabled = run
        self.thrust_force, self.twist_torque = (self.load if self.phase == "run" else (0.0, 0.0))
        self.insertion_depth, self.roll_angle = x, th
        return True
