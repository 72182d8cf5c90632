//! Fig. 8 of the VES paper reproduced on the simulated rig (plant + servo in-process, 1 kHz).
//! Curves are written as CSV under `CARGO_TARGET_TMPDIR`.

use std::path::PathBuf;

use ves_device_bridge::config::RigConfig;
use ves_device_bridge::fig8::{self, ElasticModeParams, FreeModeParams};

fn out_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fig8");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Fig. 8(a): free mode, hand moving the scope at 5 cm/s. Requirement: reactive force
/// < 0.1 N RMS (true hand force and measured sensor force, over the whole move incl. ramps).
#[test]
fn fig8a_free_mode_reactive_force_is_small() {
    let r = fig8::free_mode(&FreeModeParams::default()).unwrap();
    fig8::write_samples_csv(&out_dir().join("free_mode.csv"), &r.samples).unwrap();
    eprintln!(
        "free mode: RMS hand force {:.4} N (cruise {:.4} N), RMS measured {:.4} N, peak {:.4} N, max grip compression {:.3} mm",
        r.rms_hand_force_n,
        r.rms_hand_force_cruise_n,
        r.rms_measured_force_n,
        r.peak_hand_force_n,
        r.max_grip_compression_m * 1e3
    );
    assert!(
        r.rms_hand_force_n < 0.1,
        "RMS hand force {}",
        r.rms_hand_force_n
    );
    assert!(
        r.rms_measured_force_n < 0.1,
        "RMS measured force {}",
        r.rms_measured_force_n
    );
    let last = r.samples.last().unwrap();
    assert!(
        (last.scope_depth_m - 0.10).abs() < 1e-3,
        "scope followed the hand: {}",
        last.scope_depth_m
    );
}

/// Fig. 8(b): elastic mode for k = 100, 200, 400 N/m without slip. Requirements: fitted slope
/// within 5 % of k; no roller slip; scope returns to the contact depth within 0.5 mm after the
/// hand lets go.
#[test]
fn fig8b_elastic_mode_is_linear_and_returns() {
    let p = ElasticModeParams::default();
    let curves = fig8::elastic_mode(&p).unwrap();
    fig8::write_elastic_csv(&out_dir().join("elastic_mode.csv"), &curves).unwrap();
    for c in &curves {
        fig8::write_samples_csv(
            &out_dir().join(format!("elastic_k{}.csv", c.stiffness_n_per_m)),
            &c.samples,
        )
        .unwrap();
        eprintln!(
            "elastic k={} N/m: slope {:.2} N/m ({:+.2} %; true hand force vs true depth {:.2} N/m), max line deviation {:.3} N ({:.2} %), slip {}, return error {:+.3} mm",
            c.stiffness_n_per_m,
            c.fitted_slope_n_per_m,
            100.0 * c.slope_error_rel,
            c.true_slope_n_per_m,
            c.max_line_deviation_n,
            100.0 * c.max_line_deviation_rel,
            c.any_slip,
            c.return_error_m * 1e3
        );
        assert!(
            c.slope_error_rel.abs() < 0.05,
            "k={} slope {}",
            c.stiffness_n_per_m,
            c.fitted_slope_n_per_m
        );
        assert!(!c.any_slip, "k={} slipped", c.stiffness_n_per_m);
        let true_err = (c.true_slope_n_per_m - c.stiffness_n_per_m) / c.stiffness_n_per_m;
        assert!(
            true_err.abs() < 0.05,
            "k={} true slope {}",
            c.stiffness_n_per_m,
            c.true_slope_n_per_m
        );
        assert!(
            c.return_error_m.abs() < 5e-4,
            "k={} return error {}",
            c.stiffness_n_per_m,
            c.return_error_m
        );
    }
}

/// Fig. 8(b) divergence: with a low roller preload (4.5 N per roller: static thrust capacity
/// 2·cos45·μ_s·N ≈ 5.7 N) the rollers slip before the 8 N peak and the measured force departs
/// from the theoretical line, as in the paper. Requirements: slip occurs, and the deviation
/// from the line exceeds 15 % of the peak theoretical force for every stiffness. Because the
/// encoders read the scope itself (not the rollers), the scope still returns to the contact
/// depth (checked within 0.5 mm).
#[test]
fn fig8b_elastic_mode_diverges_with_low_preload_slip() {
    let mut cfg = RigConfig::default();
    cfg.rollers.preload_n = 4.5;
    // As in the paper's untuned servo: the position loop may use the full static traction.
    cfg.servo.traction_fraction = 1.0;
    let p = ElasticModeParams {
        config: cfg,
        ..ElasticModeParams::default()
    };
    let curves = fig8::elastic_mode(&p).unwrap();
    fig8::write_elastic_csv(&out_dir().join("elastic_mode_slip.csv"), &curves).unwrap();
    for c in &curves {
        fig8::write_samples_csv(
            &out_dir().join(format!("elastic_slip_k{}.csv", c.stiffness_n_per_m)),
            &c.samples,
        )
        .unwrap();
        eprintln!(
            "low preload k={} N/m: slope {:.2} N/m ({:+.2} %), max line deviation {:.3} N ({:.1} % of peak), slip fraction {:.2}, return error {:+.3} mm",
            c.stiffness_n_per_m,
            c.fitted_slope_n_per_m,
            100.0 * c.slope_error_rel,
            c.max_line_deviation_n,
            100.0 * c.max_line_deviation_rel,
            c.slip_fraction,
            c.return_error_m * 1e3
        );
        assert!(c.any_slip, "k={} expected slip", c.stiffness_n_per_m);
        assert!(
            c.max_line_deviation_rel > 0.15,
            "k={} deviation {}",
            c.stiffness_n_per_m,
            c.max_line_deviation_rel
        );
        assert!(
            c.return_error_m.abs() < 5e-4,
            "k={} return error {}",
            c.stiffness_n_per_m,
            c.return_error_m
        );
    }
}
