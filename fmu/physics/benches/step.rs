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

use criterion::{criterion_group, criterion_main, Criterion};
use ves_physics::scenario::{AnchorSpec, ColonBodySpec, TetherSpec};
use ves_physics::{DriveInputs, Scenario, Schedule, Simulation};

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
    let mut t: Vec<f64> = (0..n)
        .map(|_| {
            let s = Instant::now();
            sim.step(h, inp).expect("bench step");
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[n / 2]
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
