//! Reproduction of the paper's Fig. 8 on the simulated rig: plant ([`Rig`]) and host
//! controller ([`HostController`]) in one in-process loop at the servo rate, no sockets.
//!
//! * [`free_mode`] — Fig. 8(a): a position-driven hand moves the scope at constant speed in
//!   free mode; the reactive force should stay near zero.
//! * [`elastic_mode`] — Fig. 8(b): the hand pushes into a virtual spring beyond a contact
//!   depth for several stiffnesses; force versus deformation should follow the line F = k·d
//!   while the rollers stick, diverge from it when they slip, and after the hand lets go the
//!   scope should return to the depth where contact began.
//!
//! The loop has one servo period of transport delay (the command computed from frame k is
//! applied during plant step k + 1), as on the real rig.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::config::RigConfig;
use crate::error::Result;
use crate::host::HostController;
use crate::mechanism::{HandInput, Rig};
use crate::protocol::{CommandFrame, CMD_ENABLE_LINEAR, CMD_ENABLE_ROTARY};
use crate::servo::{ElasticParams, ServoMode};
use crate::virtual_rig::status_from_outputs;

/// One servo period of the closed loop.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LoopSample {
    /// Time \[s\].
    pub t_s: f64,
    /// Prescribed hand depth \[m\] (NaN when the hand is force-driven).
    pub hand_depth_m: f64,
    /// True scope depth \[m\].
    pub scope_depth_m: f64,
    /// Encoder depth seen by the host \[m\].
    pub measured_depth_m: f64,
    /// Servo's theoretical depth x_t \[m\].
    pub theoretical_depth_m: f64,
    /// True force of the hand on the scope \[N\] (what the trainee feels).
    pub hand_force_n: f64,
    /// Tared, filtered sensor force seen by the host \[N\].
    pub measured_force_n: f64,
    /// Wrench command after safety \[N\].
    pub command_force_n: f64,
    /// Linear-motor voltage \[V\].
    pub voltage_v: f64,
    /// Any roller slipping.
    pub slipping: bool,
}

/// Plant + host controller in one loop.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// The plant.
    pub rig: Rig,
    /// The host controller.
    pub host: HostController,
    pending: CommandFrame,
    seq: u32,
    dt: f64,
}

impl ClosedLoop {
    /// Build from a configuration; motors off until [`Self::start`].
    pub fn new(cfg: &RigConfig) -> Result<Self> {
        Ok(Self {
            rig: Rig::new(cfg)?,
            host: HostController::new(cfg)?,
            pending: CommandFrame::default(),
            seq: 0,
            dt: 1.0 / cfg.servo.rate_hz,
        })
    }

    /// Servo period \[s\].
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Run the start-up sequence (encoder zero, sensor tare) with the hand off the scope,
    /// then enable the motors in `mode`.
    pub fn start(&mut self, mode: ServoMode) {
        let n = self.rig.config().safety.tare_samples + 2;
        for _ in 0..n {
            self.step(HandInput::RELEASED);
        }
        self.host.set_mode(mode);
        self.host.request_enable(true);
    }

    /// One servo period with the given hand input.
    pub fn step(&mut self, hand: HandInput) -> LoopSample {
        let cmd = self.pending;
        self.rig.set_motor_enabled([
            cmd.flags & CMD_ENABLE_LINEAR != 0,
            cmd.flags & CMD_ENABLE_ROTARY != 0,
        ]);
        let out = self.rig.step(
            self.dt,
            [cmd.motor_voltage_v[0] as f64, cmd.motor_voltage_v[1] as f64],
            hand,
        );
        self.seq = self.seq.wrapping_add(1);
        let st = status_from_outputs(&out, self.seq, 0, 0, cmd.seq);
        self.host.on_status(out.t_s, &st);
        self.pending = self.host.cycle(out.t_s);
        let m = self.host.measurement().copied().unwrap_or_default();
        let rep = self.host.last_report();
        LoopSample {
            t_s: out.t_s,
            hand_depth_m: match hand {
                HandInput::Position { depth_m, .. } => depth_m,
                HandInput::Force { .. } => f64::NAN,
            },
            scope_depth_m: out.scope.depth_m,
            measured_depth_m: m.depth_m,
            theoretical_depth_m: self.host.servo().theoretical_position().0,
            hand_force_n: out.hand_wrench.force_n,
            measured_force_n: m.load.force_n,
            command_force_n: rep.filtered.wrench.force_n,
            voltage_v: rep.voltages_v[0],
            slipping: out.slipping.iter().any(|s| *s),
        }
    }
}

/// Smooth point-to-point move: cosine velocity ramps of `ramp_s` at both ends, cruise speed
/// `speed`, total distance `travel`. Returns (position, velocity) at `t` (t < 0: at rest).
pub fn smooth_move(t: f64, speed: f64, ramp_s: f64, travel: f64) -> (f64, f64) {
    use std::f64::consts::PI;
    let total = travel / speed + ramp_s;
    let acc_dist = |tt: f64| speed * (tt / 2.0 - ramp_s / (2.0 * PI) * (PI * tt / ramp_s).sin());
    if t <= 0.0 {
        (0.0, 0.0)
    } else if t < ramp_s {
        (acc_dist(t), speed * 0.5 * (1.0 - (PI * t / ramp_s).cos()))
    } else if t < total - ramp_s {
        (acc_dist(ramp_s) + speed * (t - ramp_s), speed)
    } else if t < total {
        let (x, v) = smooth_move(total - t, speed, ramp_s, travel);
        (travel - x, v)
    } else {
        (travel, 0.0)
    }
}

/// Fig. 8(a) experiment parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FreeModeParams {
    /// Rig configuration.
    pub config: RigConfig,
    /// Cruise speed of the hand \[m/s\]. Default 0.05.
    pub speed_m_s: f64,
    /// Distance moved \[m\]. Default 0.10.
    pub travel_m: f64,
    /// Duration of each cosine velocity ramp \[s\]. Default 0.3.
    pub ramp_s: f64,
    /// Rest before and after the move \[s\]. Default 0.3.
    pub rest_s: f64,
}

impl Default for FreeModeParams {
    fn default() -> Self {
        Self {
            config: RigConfig::default(),
            speed_m_s: 0.05,
            travel_m: 0.10,
            ramp_s: 0.3,
            rest_s: 0.3,
        }
    }
}

/// Fig. 8(a) result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FreeModeResult {
    /// All samples after start-up.
    pub samples: Vec<LoopSample>,
    /// RMS of the true hand force during the move (ramps included) \[N\].
    pub rms_hand_force_n: f64,
    /// RMS of the measured (sensor) force during the move \[N\].
    pub rms_measured_force_n: f64,
    /// RMS of the true hand force during the constant-speed part only \[N\].
    pub rms_hand_force_cruise_n: f64,
    /// Largest |hand force| during the move \[N\].
    pub peak_hand_force_n: f64,
    /// Largest |hand depth − scope depth| during the move \[m\].
    pub max_grip_compression_m: f64,
}

fn rms(it: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = it.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    if n == 0 {
        0.0
    } else {
        (s / n as f64).sqrt()
    }
}

/// Run the free-mode experiment.
pub fn free_mode(p: &FreeModeParams) -> Result<FreeModeResult> {
    let mut lp = ClosedLoop::new(&p.config)?;
    lp.start(ServoMode::Free);
    let dt = lp.dt();
    let x0 = lp.rig.scope_state().depth_m;
    let total = p.travel_m / p.speed_m_s + p.ramp_s;
    let n = ((total + 2.0 * p.rest_s) / dt).round() as usize;
    let mut samples = Vec::with_capacity(n);
    let mut moving = Vec::new();
    let mut cruise = Vec::new();
    for k in 1..=n {
        let tm = k as f64 * dt - p.rest_s;
        let (x, v) = smooth_move(tm, p.speed_m_s, p.ramp_s, p.travel_m);
        let s = lp.step(HandInput::Position {
            depth_m: x0 + x,
            roll_rad: 0.0,
            v_m_s: v,
            omega_rad_s: 0.0,
        });
        if tm > 0.0 && tm < total {
            moving.push(s);
            if tm > p.ramp_s && tm < total - p.ramp_s {
                cruise.push(s);
            }
        }
        samples.push(s);
    }
    Ok(FreeModeResult {
        rms_hand_force_n: rms(moving.iter().map(|s| s.hand_force_n)),
        rms_measured_force_n: rms(moving.iter().map(|s| s.measured_force_n)),
        rms_hand_force_cruise_n: rms(cruise.iter().map(|s| s.hand_force_n)),
        peak_hand_force_n: moving.iter().fold(0.0, |m, s| m.max(s.hand_force_n.abs())),
        max_grip_compression_m: moving
            .iter()
            .fold(0.0, |m, s| m.max((s.hand_depth_m - s.scope_depth_m).abs())),
        samples,
    })
}

/// Fig. 8(b) experiment parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ElasticModeParams {
    /// Rig configuration (lower `rollers.preload_n` to provoke slip).
    pub config: RigConfig,
    /// Virtual spring stiffnesses \[N/m\]. Default \[100, 200, 400\].
    pub stiffnesses_n_per_m: Vec<f64>,
    /// Contact depth, relative to the start-up zero \[m\]. Default 0.01.
    pub contact_depth_m: f64,
    /// Force at the deepest point of the push \[N\]; deformation = this / k. Default 8.
    pub max_force_n: f64,
    /// Hand speed during the push \[m/s\]. Default 0.01.
    pub push_speed_m_s: f64,
    /// Hold at the deepest point \[s\]. Default 0.3.
    pub hold_s: f64,
    /// Time after the hand lets go \[s\]. Default 1.5.
    pub release_s: f64,
}

impl Default for ElasticModeParams {
    fn default() -> Self {
        Self {
            config: RigConfig::default(),
            stiffnesses_n_per_m: vec![100.0, 200.0, 400.0],
            contact_depth_m: 0.01,
            max_force_n: 8.0,
            push_speed_m_s: 0.01,
            hold_s: 0.3,
            release_s: 1.5,
        }
    }
}

/// Fig. 8(b) result for one stiffness.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ElasticCurve {
    /// Set stiffness k \[N/m\].
    pub stiffness_n_per_m: f64,
    /// All samples after start-up.
    pub samples: Vec<LoopSample>,
    /// Push phase in contact: (deformation \[m\] from the encoder, measured force \[N\]).
    pub curve: Vec<(f64, f64)>,
    /// Least-squares slope of force over deformation, 10–90 % of the deformation range \[N/m\].
    pub fitted_slope_n_per_m: f64,
    /// (fitted − set) / set.
    pub slope_error_rel: f64,
    /// Same fit on the true quantities (hand force over true depth − contact) [N/m].
    pub true_slope_n_per_m: f64,
    /// Largest |F − k·d| along the push \[N\].
    pub max_line_deviation_n: f64,
    /// Largest |F − k·d| relative to the peak theoretical force k·d_max.
    pub max_line_deviation_rel: f64,
    /// Any roller slipped during the run.
    pub any_slip: bool,
    /// Fraction of push samples with a roller slipping.
    pub slip_fraction: f64,
    /// Scope depth at the end minus the contact depth \[m\].
    pub return_error_m: f64,
}

fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    if n < 2.0 {
        return f64::NAN;
    }
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// Run the elastic-mode experiment for each stiffness.
pub fn elastic_mode(p: &ElasticModeParams) -> Result<Vec<ElasticCurve>> {
    let mut curves = Vec::new();
    for &k in &p.stiffnesses_n_per_m {
        let mut lp = ClosedLoop::new(&p.config)?;
        let x0 = lp.rig.scope_state().depth_m;
        lp.start(ServoMode::Elastic(ElasticParams {
            contact_depth_m: p.contact_depth_m,
            stiffness_n_per_m: k,
            roll_stiffness_nm_per_rad: 0.0,
        }));
        let dt = lp.dt();
        let d_max = p.max_force_n / k;
        // Hand travel: to the contact, the deformation, plus the grip compression at max force.
        let travel = p.contact_depth_m + d_max + p.max_force_n / p.config.hand.stiffness_n_per_m;
        let ramp = 0.2;
        let t_push = travel / p.push_speed_m_s + ramp;
        let rest = 0.2;
        let mut samples = Vec::new();
        let mut curve = Vec::new();
        let mut true_curve = Vec::new();
        let mut slip_push = 0usize;
        let n_push = ((rest + t_push + p.hold_s) / dt).round() as usize;
        let mut last_hand = 0.0;
        for kk in 1..=n_push {
            let tm = kk as f64 * dt - rest;
            let (x, v) = smooth_move(tm, p.push_speed_m_s, ramp, travel);
            last_hand = x0 + x;
            let s = lp.step(HandInput::Position {
                depth_m: x0 + x,
                roll_rad: 0.0,
                v_m_s: v,
                omega_rad_s: 0.0,
            });
            let d = s.measured_depth_m - p.contact_depth_m;
            if tm > 0.0 && tm < t_push && d > 0.0 {
                curve.push((d, s.measured_force_n));
                true_curve.push((s.scope_depth_m - x0 - p.contact_depth_m, s.hand_force_n));
                if s.slipping {
                    slip_push += 1;
                }
            }
            samples.push(s);
        }
        let _ = last_hand;
        let n_rel = (p.release_s / dt).round() as usize;
        for _ in 0..n_rel {
            samples.push(lp.step(HandInput::RELEASED));
        }
        let d_span = curve.iter().fold(0.0f64, |m, c| m.max(c.0));
        let fit: Vec<(f64, f64)> = curve
            .iter()
            .copied()
            .filter(|c| c.0 >= 0.1 * d_span && c.0 <= 0.9 * d_span)
            .collect();
        let fitted = slope(&fit);
        let true_fit: Vec<(f64, f64)> = true_curve
            .iter()
            .copied()
            .filter(|c| c.0 >= 0.1 * d_span && c.0 <= 0.9 * d_span)
            .collect();
        let dev = curve
            .iter()
            .fold(0.0f64, |m, c| m.max((c.1 - k * c.0).abs()));
        let end = lp.rig.scope_state().depth_m - x0;
        curves.push(ElasticCurve {
            stiffness_n_per_m: k,
            fitted_slope_n_per_m: fitted,
            slope_error_rel: (fitted - k) / k,
            true_slope_n_per_m: slope(&true_fit),
            max_line_deviation_n: dev,
            max_line_deviation_rel: dev / (k * d_span.max(1e-12)),
            any_slip: samples.iter().any(|s| s.slipping),
            slip_fraction: slip_push as f64 / curve.len().max(1) as f64,
            return_error_m: end - p.contact_depth_m,
            curve,
            samples,
        });
    }
    Ok(curves)
}

/// Write loop samples as CSV (header line, one row per sample).
pub fn write_samples_csv(path: &Path, samples: &[LoopSample]) -> Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        f,
        "t_s,hand_depth_m,scope_depth_m,measured_depth_m,theoretical_depth_m,hand_force_n,measured_force_n,command_force_n,voltage_v,slipping"
    )?;
    for s in samples {
        writeln!(
            f,
            "{},{},{},{},{},{},{},{},{},{}",
            s.t_s,
            s.hand_depth_m,
            s.scope_depth_m,
            s.measured_depth_m,
            s.theoretical_depth_m,
            s.hand_force_n,
            s.measured_force_n,
            s.command_force_n,
            s.voltage_v,
            s.slipping as u8
        )?;
    }
    f.flush()?;
    Ok(())
}

/// Write elastic curves as CSV: stiffness, deformation, measured force, theoretical force.
pub fn write_elastic_csv(path: &Path, curves: &[ElasticCurve]) -> Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        f,
        "stiffness_n_per_m,deformation_m,measured_force_n,theoretical_force_n"
    )?;
    for c in curves {
        for &(d, force) in &c.curve {
            writeln!(
                f,
                "{},{},{},{}",
                c.stiffness_n_per_m,
                d,
                force,
                c.stiffness_n_per_m * d
            )?;
        }
    }
    f.flush()?;
    Ok(())
}
