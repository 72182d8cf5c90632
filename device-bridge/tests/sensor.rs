//! Encoders and six-axis force sensor.

// Index loops over parallel fixed-size arrays read clearer than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use ves_device_bridge::config::{ForceSensorConfig, RigConfig};
use ves_device_bridge::sensor::*;

#[test]
fn calibration_inverse_with_crosstalk() {
    let mut c = ForceSensorConfig::default().calibration;
    for (i, row) in c.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            if i != j {
                *v = 2e-5 * ((i * 6 + j) as f64).sin();
            }
        }
    }
    let m = Matrix6(c);
    let inv = m.inverse().unwrap();
    let x = [1.0, -2.0, 3.0, 0.1, -0.2, 0.3];
    let y = m.mul_vec(&inv.mul_vec(&x));
    for i in 0..6 {
        assert!((y[i] - x[i]).abs() < 1e-12);
    }
    assert!(Matrix6([[0.0; 6]; 6]).inverse().is_none());
}

#[test]
fn force_sensor_round_trip_noise_and_determinism() {
    let cfg = ForceSensorConfig::default();
    let w = scope_load_to_sensor_wrench(
        ves_device_bridge::Wrench {
            force_n: 3.0,
            torque_nm: -0.05,
        },
        0.05,
    );
    let want = [3.0, 0.0, 0.0, -0.05, 0.15, 0.0];
    for i in 0..6 {
        assert!((w[i] - want[i]).abs() < 1e-15, "{w:?}");
    }
    let mut a = ForceSensor::new(&cfg);
    let mut b = ForceSensor::new(&cfg);
    let mut cal = ForceCalibration::new(&cfg);
    cal.offset_counts = cfg.offset_counts;
    let n = 20_000;
    let (mut sum, mut sq) = (0.0, 0.0);
    for _ in 0..n {
        let ra = a.measure(&w);
        assert_eq!(ra, b.measure(&w), "same seed, same noise");
        let fx = cal.scope_load(&ra).force_n;
        sum += fx;
        sq += (fx - 3.0) * (fx - 3.0);
    }
    let mean = sum / n as f64;
    let std = (sq / n as f64).sqrt();
    // σ = 10 counts × 1 mN; rounding adds 1/√12 count. Mean within 4σ/√n.
    assert!(
        (mean - 3.0).abs() < 4.0 * 0.01 / (n as f64).sqrt(),
        "mean {mean}"
    );
    assert!((std - 0.01).abs() < 0.0006, "std {std}");
}

#[test]
fn sensor_saturates_at_full_scale() {
    let cfg = ForceSensorConfig {
        noise_std_counts: [0.0; 6],
        ..ForceSensorConfig::default()
    };
    let mut s = ForceSensor::new(&cfg);
    let raw = s.measure(&[1e9, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(raw[0], cfg.full_scale_counts);
}

#[test]
fn encoder_quantisation() {
    let cfg = RigConfig::default();
    let e = Encoders::new(&cfg.encoders, cfg.scope.radius_m());
    let q = e.insertion_m_per_count();
    assert!((q - std::f64::consts::TAU * 0.008 / 10_000.0).abs() < 1e-18);
    assert_eq!(e.counts(0.0, 0.0), [0, 0]);
    assert_eq!(e.counts(0.999 * q, 0.0)[0], 0);
    assert_eq!(e.counts(1.001 * q, 0.0)[0], 1);
    assert_eq!(e.counts(-0.001 * q, 0.0)[0], -1);
    let rq = e.roll_rad_per_count();
    assert!((rq - std::f64::consts::TAU * 0.008 / (10_000.0 * 0.006)).abs() < 1e-15);
    for x in [0.0123, -0.2, 0.5] {
        let c = e.counts(x, -x);
        let (xm, rm) = e.position(c, [0, 0]);
        assert!((xm - x).abs() <= q && (rm + x).abs() <= rq);
    }
}

#[test]
fn xorshift_normal_statistics() {
    let mut r = XorShift64::new(42);
    let n = 100_000;
    let v: Vec<f64> = (0..n).map(|_| r.next_normal()).collect();
    let mean = v.iter().sum::<f64>() / n as f64;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
    assert!(mean.abs() < 0.015, "{mean}");
    assert!((var - 1.0).abs() < 0.02, "{var}");
}
