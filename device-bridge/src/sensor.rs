//! Sensors: the two insertion-hole encoders and the six-axis force sensor beneath the
//! mechanism (paper §3.4), plus the small deterministic random generator for sensor noise.
//!
//! Rig side ([`ForceSensor::measure`], [`Encoders::counts`]) turns true physical quantities
//! into raw integers; host side ([`ForceCalibration`], [`Encoders::position`]) turns them
//! back into SI. This is the only place where counts appear.

use crate::config::{EncoderConfig, ForceSensorConfig};
use crate::roller::Wrench;

/// A 6×6 matrix (row-major), used for the force-sensor calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Matrix6(pub [[f64; 6]; 6]);

impl Matrix6 {
    /// Identity.
    pub fn identity() -> Self {
        let mut m = [[0.0; 6]; 6];
        for (i, r) in m.iter_mut().enumerate() {
            r[i] = 1.0;
        }
        Matrix6(m)
    }

    /// y = M·x.
    pub fn mul_vec(&self, x: &[f64; 6]) -> [f64; 6] {
        let mut y = [0.0; 6];
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = (0..6).map(|j| self.0[i][j] * x[j]).sum();
        }
        y
    }

    /// Inverse by Gauss–Jordan elimination with partial pivoting; `None` if the matrix is
    /// singular or its pivots span more than 12 decades (numerically singular).
    pub fn inverse(&self) -> Option<Matrix6> {
        let mut a = self.0;
        let mut inv = Matrix6::identity().0;
        let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        if scale.is_nan() || scale <= 0.0 || !scale.is_finite() {
            return None;
        }
        for col in 0..6 {
            let piv = (col..6).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
            if a[piv][col].abs() < 1e-12 * scale {
                return None;
            }
            a.swap(col, piv);
            inv.swap(col, piv);
            let p = a[col][col];
            for j in 0..6 {
                a[col][j] /= p;
                inv[col][j] /= p;
            }
            for i in 0..6 {
                if i != col {
                    let f = a[i][col];
                    if f != 0.0 {
                        for j in 0..6 {
                            a[i][j] -= f * a[col][j];
                            inv[i][j] -= f * inv[col][j];
                        }
                    }
                }
            }
        }
        Some(Matrix6(inv))
    }
}

/// xorshift64* pseudo-random generator (Vigna 2016): tiny, deterministic for a given seed.
#[derive(Debug, Clone, PartialEq)]
pub struct XorShift64 {
    state: u64,
    spare_normal: Option<f64>,
}

impl XorShift64 {
    /// Seeded generator; seed 0 is remapped to a fixed non-zero constant.
    pub fn new(seed: u64) -> Self {
        let state = if seed == 0 {
            0x9E37_79B9_7F4A_7C15
        } else {
            seed
        };
        Self {
            state,
            spare_normal: None,
        }
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.state;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.state = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in the open interval (0, 1).
    pub fn next_open01(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Standard normal deviate (Box–Muller, the second value is kept for the next call).
    pub fn next_normal(&mut self) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        let u1 = self.next_open01();
        let u2 = self.next_open01();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * std::f64::consts::PI * u2).sin_cos();
        self.spare_normal = Some(r * s);
        r * c
    }
}

/// The physical six-axis wrench at the sensor origin: \[Fx, Fy, Fz, Mx, My, Mz\] \[N, N·m\].
pub type Wrench6 = [f64; 6];

/// Map the force the scope exerts on the rollers (axial force along sensor x, torque about
/// the scope axis) to the six-axis wrench at the sensor origin, the scope axis running at
/// height `h` \[m\] above it: M = r × F with r = (0, 0, h).
pub fn scope_load_to_sensor_wrench(load_on_mechanism: Wrench, h: f64) -> Wrench6 {
    let fx = load_on_mechanism.force_n;
    [fx, 0.0, 0.0, load_on_mechanism.torque_nm, h * fx, 0.0]
}

/// Rig-side force-sensor model: raw = C⁻¹·w + offset + noise, rounded and saturated.
#[derive(Debug, Clone)]
pub struct ForceSensor {
    cfg: ForceSensorConfig,
    c_inv: Matrix6,
    rng: XorShift64,
}

impl ForceSensor {
    /// Build from a validated configuration (the calibration matrix must be invertible).
    pub fn new(cfg: &ForceSensorConfig) -> Self {
        let c_inv = Matrix6(cfg.calibration)
            .inverse()
            .expect("validated calibration is invertible");
        Self {
            cfg: cfg.clone(),
            c_inv,
            rng: XorShift64::new(cfg.noise_seed),
        }
    }

    /// Raw channel counts for the true wrench `w` at the sensor origin.
    pub fn measure(&mut self, w: &Wrench6) -> [i32; 6] {
        let ideal = self.ideal_counts(w);
        let fs = self.cfg.full_scale_counts as f64;
        let mut raw = [0i32; 6];
        for i in 0..6 {
            let x = ideal[i] + self.cfg.noise_std_counts[i] * self.rng.next_normal();
            raw[i] = x.round().clamp(-fs, fs) as i32;
        }
        raw
    }

    /// The channels' noise-free, unquantised reading of the wrench `w` \[counts\]: C⁻¹·w plus
    /// the zero-load offset (what [`Self::measure`] rounds after adding noise).
    pub fn ideal_counts(&self, w: &Wrench6) -> [f64; 6] {
        let mut x = self.c_inv.mul_vec(w);
        for (xi, o) in x.iter_mut().zip(&self.cfg.offset_counts) {
            *xi += o;
        }
        x
    }
}

/// Host-side conversion of raw counts to SI: w = C·(raw − tare_offset).
#[derive(Debug, Clone, PartialEq)]
pub struct ForceCalibration {
    /// Calibration matrix C \[N or N·m per count\].
    pub matrix: Matrix6,
    /// Zero-load offset determined by taring \[counts\].
    pub offset_counts: [f64; 6],
    /// Scope-axis height above the sensor origin \[m\].
    pub scope_axis_height_m: f64,
    tare_sum: [f64; 6],
    tare_n: u32,
}

impl ForceCalibration {
    /// Calibration with a zero offset (not tared yet).
    pub fn new(cfg: &ForceSensorConfig) -> Self {
        Self {
            matrix: Matrix6(cfg.calibration),
            offset_counts: [0.0; 6],
            scope_axis_height_m: cfg.scope_axis_height_m,
            tare_sum: [0.0; 6],
            tare_n: 0,
        }
    }

    /// Six-axis wrench \[N, N·m\] at the sensor origin.
    pub fn wrench6(&self, raw: &[i32; 6]) -> Wrench6 {
        let mut d = [0.0; 6];
        for i in 0..6 {
            d[i] = raw[i] as f64 - self.offset_counts[i];
        }
        self.matrix.mul_vec(&d)
    }

    /// The load the scope puts on the mechanism: axial force Fx \[N\] and roll torque Mx \[N·m\].
    /// In quasi-statics this is the trainee's push and twist.
    pub fn scope_load(&self, raw: &[i32; 6]) -> Wrench {
        let w = self.wrench6(raw);
        Wrench {
            force_n: w[0],
            torque_nm: w[3],
        }
    }

    /// Restart taring.
    pub fn begin_tare(&mut self) {
        self.tare_sum = [0.0; 6];
        self.tare_n = 0;
    }

    /// Add one unloaded sample; returns the number collected so far.
    pub fn add_tare_sample(&mut self, raw: &[i32; 6]) -> u32 {
        for (sum, r) in self.tare_sum.iter_mut().zip(raw) {
            *sum += *r as f64;
        }
        self.tare_n += 1;
        self.tare_n
    }

    /// Adopt the mean of the collected samples as the offset; false if none were collected.
    pub fn finish_tare(&mut self) -> bool {
        if self.tare_n == 0 {
            return false;
        }
        for i in 0..6 {
            self.offset_counts[i] = self.tare_sum[i] / self.tare_n as f64;
        }
        true
    }
}

/// The two measuring-wheel encoders at the insertion hole.
#[derive(Debug, Clone, PartialEq)]
pub struct Encoders {
    cfg: EncoderConfig,
    scope_radius_m: f64,
}

impl Encoders {
    /// Encoders for a scope of radius `scope_radius_m` \[m\].
    pub fn new(cfg: &EncoderConfig, scope_radius_m: f64) -> Self {
        Self {
            cfg: cfg.clone(),
            scope_radius_m,
        }
    }

    /// Insertion resolution \[m per count\] = 2π·r_wheel / counts_per_rev.
    pub fn insertion_m_per_count(&self) -> f64 {
        std::f64::consts::TAU * self.cfg.insertion_wheel_radius_m
            / self.cfg.insertion_counts_per_rev as f64
    }

    /// Roll resolution \[rad of scope roll per count\]: the wheel rolls on the scope surface,
    /// so one count is 2π·r_wheel/(cpr·r_s).
    pub fn roll_rad_per_count(&self) -> f64 {
        std::f64::consts::TAU * self.cfg.roll_wheel_radius_m
            / (self.cfg.roll_counts_per_rev as f64 * self.scope_radius_m)
    }

    /// Quantised counts \[insertion, roll\] for the true depth \[m\] and roll \[rad\] (floor, i.e.
    /// the count changes on an edge).
    pub fn counts(&self, depth_m: f64, roll_rad: f64) -> [i64; 2] {
        self.continuous_counts(depth_m, roll_rad)
            .map(|c| c.floor() as i64)
    }

    /// Unquantised counts \[insertion, roll\]: depth and roll in units of one count (what
    /// [`Self::counts`] floors).
    pub fn continuous_counts(&self, depth_m: f64, roll_rad: f64) -> [f64; 2] {
        [
            depth_m / self.insertion_m_per_count(),
            roll_rad / self.roll_rad_per_count(),
        ]
    }

    /// Depth \[m\] and roll \[rad\] of `counts` relative to the `zero` counts latched at start-up.
    pub fn position(&self, counts: [i64; 2], zero: [i64; 2]) -> (f64, f64) {
        (
            (counts[0] - zero[0]) as f64 * self.insertion_m_per_count(),
            (counts[1] - zero[1]) as f64 * self.roll_rad_per_count(),
        )
    }
}
