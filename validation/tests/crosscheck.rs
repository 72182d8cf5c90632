//! Solver cross-check against cvxpy + ECOS in the project's venv (`scripts/setup-venv.sh`).
//! Without the venv the test is skipped with a message, except under CI (`CI` set), where the
//! venv is required.

use std::path::PathBuf;

use ves_validation::cases::crosscheck::{self, find_python, python_ready};

#[test]
fn conic_programs_agree_with_an_independent_solver() {
    let Some(python) = find_python().filter(|p| python_ready(p)) else {
        assert!(
            std::env::var("CI").is_err(),
            "CI: no venv with cvxpy + ecos; run scripts/setup-venv.sh first"
        );
        eprintln!("SKIPPED: no Python venv with cvxpy + ecos (run scripts/setup-venv.sh)");
        return;
    };
    let mut sc = ves_validation::cases::fig12::scenario();
    sc.duration = 30.0;
    let mut samples = crosscheck::sample_programs(&sc, 1000, "fig12").unwrap();
    let mut conv = ves_validation::cases::convergence::scenario().unwrap();
    conv.scope.segments = 20;
    samples.extend(crosscheck::sample_programs(&conv, 400, "convergence").unwrap());
    assert!(samples.iter().any(|s| s.contacts > 0));
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("crosscheck");
    let ag = crosscheck::cross_check(&python, &dir, &samples).unwrap();
    for a in &ag {
        eprintln!("{a:?}");
        assert_eq!(a.status, "optimal", "{}", a.label);
        assert!(
            a.objective_rel <= crosscheck::TOL,
            "{}: objective {}",
            a.label,
            a.objective_rel
        );
        assert!(
            a.x_rel <= crosscheck::PRIMAL_TOL,
            "{}: x {}",
            a.label,
            a.x_rel
        );
        assert!(
            a.impulse_rel <= crosscheck::TOL,
            "{}: impulses {}",
            a.label,
            a.impulse_rel
        );
        // The solution the simulation used (not only the posed program).
        assert!(
            a.run_objective_rel <= crosscheck::TOL,
            "{}: as-run objective {}",
            a.label,
            a.run_objective_rel
        );
        assert!(
            a.run_impulse_rel <= crosscheck::TOL,
            "{}: as-run impulses {}",
            a.label,
            a.run_impulse_rel
        );
        assert!(
            a.run_x_rel <= crosscheck::PRIMAL_TOL,
            "{}: as-run x {}",
            a.label,
            a.run_x_rel
        );
    }
}
