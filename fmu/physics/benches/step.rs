//! Benchmark of one physics step.
//!
//! (a) the paper's 5-joint model (the embedded default scenario, mid-run, in contact);
//! (b) a scope of 20 / 60 / 120 segments inserted 0.8 m into a tight (7 mm lumen radius),
//!     curved colon: 15 / 33 / 58 active contacts after warm-up.
//! (c) the 60-segment scope of (b) in the same colon shape made deformable (60 beam elements,
//!     anchored over its first 10 cm, on soft mesenteric tethers), against the rigid colon, in
//!     the same run: held insertion (steady contacts) and a 3 cm/s insertion (the contacts'
//!     colon windows move: the program's pattern is rebuilt, counted as relayouts).
//!
//! Besides criterion's statistics, the bench prints a summary (median step time per
//! configuration, ratio to 20 segments, active contacts), the number of heap
//! allocations made by 200 steps after warm-up (counting global allocator), the spread of the
//! moving insertion's step times (median, p99, max), and a size sweep of the curved scene
//! from 10 to 200 segments with the fitted exponent of step time against segment count.

use std::sync::atomic::Ordering;
use std::time::Instant;

use clarabel::solver::IPSolver;
use criterion::{criterion_group, criterion_main, Criterion};
use ves_physics::conic::solve::GAP_TOLERANCE;
use ves_physics::scenario::{AnchorSpec, ColonBodySpec, RadiusSpec, TetherSpec};
use ves_physics::{ConicProblem, DriveInputs, Scenario, Schedule, Simulation};

#[path = "../tests/support/counting.rs"]
mod counting;
use counting::{COUNT, ON};
#[path = "../tests/support/scenes.rs"]
mod scenes;
use scenes::curved;

/// The curved colon of [`curved`] made deformable: `elements` beam elements (EI and EA of
/// the second source document's colon), anchored over 0–0.1 m, tethered beyond (200 N/m²,
/// 1 N·s/m²), drag 0.5 N·s/m².
fn deformable(segments: usize, elements: usize) -> Scenario {
    let mut sc = curved(segments);
    sc.colon.body = Some(ColonBodySpec {
        elements,
        compression_stiffness: None,
        axial_stiffness: 500.0,
        bending_stiffness: 0.0025,
        mass_per_length: 0.0,
        drag: 0.5,
        axial_damping: 0.0,
        bending_damping: 0.0,
        anchors: vec![AnchorSpec {
            segment: None,
            node: None,
            s_from: Some(0.0),
            s_to: Some(0.1),
        }],
        tethers: vec![TetherSpec {
            segment: None,
            node: None,
            s_from: Some(0.1),
            s_to: Some(10.0),
            stiffness: None,
            damping: None,
            stiffness_per_length: Some(200.0),
            damping_per_length: Some(1.0),
        }],
    });
    sc
}

/// Median step time and relayouts of `steps` scripted steps of an insertion at `rate` [m/s]
/// from the warmed state.
fn moving_median(sc: &Scenario, rate: f64, steps: usize) -> (Quantiles, u64, usize, u64) {
    let mut sc = sc.clone();
    sc.drive.insertion = Schedule::Ramp {
        start: 0.8,
        rate,
        t0: 0.6,
        end: None,
    };
    let (mut sim, _) = warmed(&sc, 300);
    let r0 = sim.stats().relayouts;
    let e0 = sim.stats().energy_retries;
    let mut t: Vec<f64> = (0..steps)
        .map(|_| {
            let s = Instant::now();
            sim.step_scripted(sc.internal_step).expect("bench step");
            s.elapsed().as_secs_f64()
        })
        .collect();
    (
        Quantiles::of(&mut t),
        sim.stats().relayouts - r0,
        sim.outputs().contact_count,
        sim.stats().energy_retries - e0,
    )
}

/// Builds, warms up (so the contacts are established) and returns the simulation and the
/// held inputs.
fn warmed(sc: &Scenario, warm: usize) -> (Simulation, DriveInputs) {
    let mut sim = Simulation::new(sc).expect("valid bench scenario");
    for _ in 0..warm {
        sim.step_scripted(sc.internal_step).expect("warm-up step");
    }
    let inputs = sim.inputs_at(sim.time());
    (sim, inputs)
}

/// Median, 99th percentile and largest of a set of step times [s].
struct Quantiles {
    median: f64,
    p99: f64,
    max: f64,
}

impl Quantiles {
    fn of(t: &mut [f64]) -> Quantiles {
        t.sort_by(f64::total_cmp);
        let n = t.len();
        Quantiles {
            median: t[n / 2],
            p99: t[((n as f64 * 0.99).ceil() as usize).min(n) - 1],
            max: t[n - 1],
        }
    }
}

/// Least-squares slope of log(time) against log(segments).
fn fitted_exponent(points: &[(f64, f64)]) -> f64 {
    let xs: Vec<f64> = points.iter().map(|p| p.0.ln()).collect();
    let ys: Vec<f64> = points.iter().map(|p| p.1.ln()).collect();
    let n = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx
}

fn median_step_time(sim: &mut Simulation, inp: &DriveInputs, h: f64, n: usize) -> f64 {
    step_and_iteration_time(sim, inp, h, n).0
}

fn bench(c: &mut Criterion) {
    // (a) the paper's 5-joint model, mid-run.
    let fig12 = Scenario::default_fig12();
    let (mut sim_a, _) = warmed(&fig12, (30.0 / fig12.internal_step) as usize);
    let h_a = fig12.internal_step;
    c.bench_function("step/fig12_5_joints", |b| {
        b.iter(|| {
            sim_a.step_scripted(h_a).expect("step");
        })
    });

    // (b) 20 / 60 / 120 segments in a curved colon.
    let mut sims = Vec::new();
    for n in [20usize, 60, 120] {
        let sc = curved(n);
        let (sim, inp) = warmed(&sc, 300);
        sims.push((n, sc.internal_step, sim, inp));
    }
    let mut group = c.benchmark_group("step/curved_colon");
    for (n, h, sim, inp) in sims.iter_mut() {
        group.bench_function(format!("{n}_segments"), |b| {
            b.iter(|| {
                sim.step(*h, inp).expect("step");
            })
        });
    }
    // (c) the deformable colon of the same shape.
    let sc_c = deformable(60, 60);
    let (mut sim_c, inp_c) = warmed(&sc_c, 300);
    let h_c = sc_c.internal_step;
    group.bench_function("60_segments_deformable_colon_60_elements", |b| {
        b.iter(|| {
            sim_c.step(h_c, &inp_c).expect("step");
        })
    });
    group.finish();

    // Summary measured in one run, plus allocations after warm-up.
    println!("\nsummary (median of 300 steps each, measured back to back):");
    let med_a = median_step_time(&mut sim_a, &fig12.drive_inputs_default(), h_a, 300);
    println!(
        "  fig12 5 joints : {:8.1} us/step, {} active contacts",
        med_a * 1e6,
        sim_a.outputs().contact_count
    );
    let mut base = None;
    for (n, h, sim, inp) in sims.iter_mut() {
        let m = median_step_time(sim, inp, *h, 300);
        let b0 = *base.get_or_insert((m, *n));
        let contacts = sim.outputs().contact_count;
        println!(
            "  {n:4} segments  : {:8.1} us/step, ratio to 20 = {:5.2} (segment ratio {:.1}), {contacts} active contacts, {:.1} IPM iterations",
            m * 1e6,
            m / b0.0,
            *n as f64 / b0.1 as f64,
            sim.outputs().solver_iterations
        );
        COUNT.store(0, Ordering::SeqCst);
        ON.store(true, Ordering::SeqCst);
        for _ in 0..200 {
            sim.step(*h, inp).expect("step");
        }
        ON.store(false, Ordering::SeqCst);
        println!(
            "                   heap allocations in 200 steps after warm-up: {}",
            COUNT.load(Ordering::SeqCst)
        );
    }
    let (h60, inp60) = (sims[1].1, sims[1].3);
    let rigid60 = median_step_time(&mut sims[1].2, &inp60, h60, 300);
    let soft60 = median_step_time(&mut sim_c, &inp_c, h_c, 300);
    println!(
        "  60 segments, deformable colon (60 elements), held: {:8.1} us/step, ratio to rigid \
         {:5.2} ({:.1} us), {} active contacts, {:.1} IPM iterations",
        soft60 * 1e6,
        soft60 / rigid60,
        rigid60 * 1e6,
        sim_c.outputs().contact_count,
        sim_c.outputs().solver_iterations
    );
    let (rq, _, rc, re) = moving_median(&curved(60), 0.03, 300);
    let (dq, relayouts, dc, de) = moving_median(&sc_c, 0.03, 300);
    let (rm, dm) = (rq.median, dq.median);
    println!(
        "  60 segments, inserting at 3 cm/s, 300 steps: rigid {:8.1} us/step ({rc} contacts, \
         {re} energy retries), deformable {:8.1} us/step ({dc} contacts, {de} energy retries), \
         ratio {:5.2}, {relayouts} relayouts",
        rm * 1e6,
        dm * 1e6,
        dm / rm
    );
    for (what, q) in [("rigid", &rq), ("deformable", &dq)] {
        println!(
            "    {what:10} step-time spread: median {:8.1} us, p99 {:8.1} us ({:.2} x median), max {:8.1} us",
            q.median * 1e6,
            q.p99 * 1e6,
            q.p99 / q.median,
            q.max * 1e6
        );
    }

    // Size sweep: the curved colon held at 0.8 m, 10 to 200 segments.
    println!("\nsize sweep (curved colon, held insertion, median of 200 steps after 300):");
    let mut points = Vec::new();
    for n in [10usize, 20, 40, 80, 120, 160, 200] {
        let sc = curved(n);
        let (mut sim, inp) = warmed(&sc, 300);
        let m = median_step_time(&mut sim, &inp, sc.internal_step, 200);
        println!(
            "  {n:4} segments: {:9.1} us/step, {:4} active contacts, {:.0} IPM iterations",
            m * 1e6,
            sim.outputs().contact_count,
            sim.outputs().solver_iterations
        );
        if n >= 20 {
            points.push((n as f64, m));
        }
    }
    println!(
        "  fitted exponent of step time against segment count, 20..200: {:.3} (1 = linear)",
        fitted_exponent(&points)
    );

    clarabel_floor();
}

/// Clarabel's KKT matrix of a captured program as Clarabel factors it: the upper triangle of
/// [P, Aᵀ; A, −W²], with W² a dense 3×3 block per second-order cone and a diagonal for the
/// zero cone. Stand-in values for the scalings (−1 on a cone block's diagonal, −0.1 off it,
/// −1e-8 for the zero cone, 1e-8 where P has no diagonal entry) leave the pattern and the
/// work of the factorisation unchanged. It is factored by Clarabel's own QDLDL with its
/// default (AMD) ordering. Returns the dimension,
/// nonzeros of the matrix and of L, and the median time of one numeric factorisation and of
/// one pair of triangular solves [s] (each over `reps` repetitions).
fn kkt_factor_time(p: &ConicProblem, reps: usize) -> (usize, usize, usize, f64, f64) {
    use clarabel::algebra::CscMatrix;
    use clarabel::qdldl::{QDLDLFactorisation, QDLDLSettingsBuilder};
    let (n, dim) = (p.n, p.n + p.m);
    let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); dim];
    for (j, col) in cols.iter_mut().enumerate().take(n) {
        let mut diag = false;
        for k in p.p_colptr[j]..p.p_colptr[j + 1] {
            col.push((p.p_rowval[k], p.p_nzval[k]));
            diag |= p.p_rowval[k] == j;
        }
        if !diag {
            col.push((j, 1e-8));
        }
    }
    for j in 0..n {
        for k in p.a_colptr[j]..p.a_colptr[j + 1] {
            cols[n + p.a_rowval[k]].push((j, p.a_nzval[k]));
        }
    }
    for r in 0..p.zero_cone {
        cols[n + r].push((n + r, -1e-8));
    }
    for c in 0..p.soc3_cones {
        let r0 = n + p.zero_cone + 3 * c;
        for a in 0..3 {
            for b in 0..=a {
                cols[r0 + a].push((r0 + b, if a == b { -1.0 } else { -0.1 }));
            }
        }
    }
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for c in &mut cols {
        c.sort_by_key(|e| e.0);
        for &(r, v) in c.iter() {
            rowval.push(r);
            nzval.push(v);
        }
        colptr.push(rowval.len());
    }
    let k = CscMatrix::new(dim, dim, colptr, rowval, nzval);
    let signs: Vec<i8> = (0..dim).map(|i| if i < n { 1 } else { -1 }).collect();
    let settings = QDLDLSettingsBuilder::default()
        .Dsigns(signs)
        .build()
        .expect("QDLDL settings");
    let mut f = QDLDLFactorisation::new(&k, Some(settings)).expect("KKT factorisation");
    let mut tf: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f.refactor().expect("refactor");
            s.elapsed().as_secs_f64()
        })
        .collect();
    let mut rhs = vec![1.0; dim];
    let mut ts: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f.solve(&mut rhs);
            s.elapsed().as_secs_f64()
        })
        .collect();
    let nnz_k = k.nnz();
    let nnz_l = f.L.nnz();
    (
        dim,
        nnz_k,
        nnz_l,
        Quantiles::of(&mut tf).median,
        Quantiles::of(&mut ts).median,
    )
}

/// Steps `n` times; the median step time and Clarabel's median time per interior-point
/// iteration (its time in the step over the step's iterations), and the mean iterations.
fn step_and_iteration_time(
    sim: &mut Simulation,
    inp: &DriveInputs,
    h: f64,
    n: usize,
) -> (f64, f64, f64) {
    let mut step = Vec::with_capacity(n);
    let mut per_iter = Vec::with_capacity(n);
    let mut iters = 0.0;
    for _ in 0..n {
        let s = Instant::now();
        sim.step(h, inp).expect("bench step");
        step.push(s.elapsed().as_secs_f64());
        let o = sim.outputs();
        iters += f64::from(o.solver_iterations);
        per_iter.push(o.solver_time / f64::from(o.solver_iterations.max(1)));
    }
    (
        Quantiles::of(&mut step).median,
        Quantiles::of(&mut per_iter).median,
        iters / n as f64,
    )
}

/// Clarabel's iterations, status and solution (x, z) on a captured program at `tol`.
fn resolved(p: &ConicProblem, tol: f64) -> (u32, String, Vec<f64>, Vec<f64>) {
    let mut s = p.clarabel_solver(200, tol).expect("captured program");
    s.solve();
    let sol = &s.solution;
    (
        sol.iterations,
        format!("{:?}", sol.status),
        sol.x.clone(),
        sol.z.clone(),
    )
}

/// Largest |a − b| over the largest |b|.
fn relative_error(a: &[f64], b: &[f64]) -> f64 {
    let scale = b
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    a.iter()
        .zip(b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// What one step costs inside Clarabel, for the 1000 steps/s target (60 segments, ≥ 40
/// active contacts, step 1 ms): the curved colon of [`curved`] held at 0.8 m with a 1 ms
/// step, in its 7 mm lumen (the bench's held case) and in a 10 mm lumen (the fewest contacts
/// above 40), and the same scope moving in a straight 5 cm lumen where no slot is posed.
///
/// Per scene it prints the step and Clarabel's time per interior-point iteration, the captured
/// program's size, the time of one QDLDL factorisation of its KKT matrix and of one pair of
/// triangular solves on their own, the iterations Clarabel needs on the same program at looser
/// gap tolerances, and the bound that follows. Every Clarabel iteration factors the KKT matrix
/// once and solves with it three times (the constant part, the affine and the combined
/// direction: `IPSolver::solve` and `DefaultKKTSystem` in Clarabel 0.11), so a step costs at
/// least iterations × (factorisation + 3 solves), with everything else free: the floor printed
/// for each tolerance, beside the solution's error against a 1e-14 solve of the same program.
fn clarabel_floor() {
    println!("\nClarabel floor (60 segments, step 1 ms, median of 300 steps after 600):");
    for (what, lumen) in [("7 mm", 0.007), ("10 mm", 0.010)] {
        let mut sc = curved(60);
        sc.internal_step = 0.001;
        sc.colon.radius = RadiusSpec::Constant { value: lumen };
        let (mut sim, inp) = warmed(&sc, 600);
        let (step, per_iter, iters) =
            step_and_iteration_time(&mut sim, &inp, sc.internal_step, 300);
        let contacts = sim.outputs().contact_count;
        println!(
            "  curved colon, {what} lumen, held: {:7.1} us/step ({:.0} steps/s), {contacts} active \
             contacts, {iters:.1} IPM iterations, Clarabel {:6.1} us per iteration",
            step * 1e6,
            1.0 / step,
            per_iter * 1e6
        );
        let p = sim.last_problem();
        let (dim, nnz_k, nnz_l, t_factor, t_solve) = kkt_factor_time(&p, 400);
        println!(
            "    program: {} variables, {} rows, {} second-order cones posed; KKT {dim} x {dim}, \
             {nnz_k} nonzeros (upper), L {nnz_l} (AMD)",
            p.n, p.m, p.soc3_cones
        );
        println!(
            "    QDLDL on its own: one factorisation {:6.1} us, one pair of triangular solves \
             {:6.1} us",
            t_factor * 1e6,
            t_solve * 1e6
        );
        let tight = resolved(&p, 1e-14);
        for tol in [GAP_TOLERANCE, 1e-10, 1e-8, 1e-6] {
            let (it, status, x, z) = resolved(&p, tol);
            let floor = f64::from(it) * (t_factor + 3.0 * t_solve);
            println!(
                "    gap tolerance {tol:.0e}: {it:2} iterations ({status}), largest error against a \
                 1e-14 solve {:.1e} (velocities) / {:.1e} (impulses) of the largest; floor {it} x \
                 (factorisation + 3 solves) = {:6.0} us: at most {:5.0} steps/s",
                relative_error(&x, &tight.2),
                relative_error(&z, &tight.3),
                floor * 1e6,
                1.0 / floor
            );
        }
    }
    let mut free = Scenario::straight_lumen(60, 1.0, 0.03, 0.05, 2.0);
    free.internal_step = 0.001;
    free.drive.initial_depth = 0.5;
    free.drive.insertion = Schedule::Ramp {
        start: 0.5,
        rate: 0.03,
        t0: 0.0,
        end: None,
    };
    let (mut sim_f, inp_f) = warmed(&free, 600);
    let (step_f, _, iters_f) = step_and_iteration_time(&mut sim_f, &inp_f, free.internal_step, 300);
    println!(
        "  straight 5 cm lumen, moving at 3 cm/s: {:7.1} us/step ({:.0} steps/s), {} active \
         contacts, {} cones posed, {iters_f:.1} IPM iterations",
        step_f * 1e6,
        1.0 / step_f,
        sim_f.outputs().contact_count,
        sim_f.last_problem().soc3_cones
    );
}

trait DefaultInputs {
    fn drive_inputs_default(&self) -> DriveInputs;
}
impl DefaultInputs for Scenario {
    fn drive_inputs_default(&self) -> DriveInputs {
        DriveInputs {
            thrust_force: self.drive.thrust.eval(0.0),
            ..DriveInputs::default()
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(4));
    targets = bench
}
criterion_main!(benches);
