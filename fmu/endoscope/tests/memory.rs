//! 10,000 instantiate/free cycles with flat memory (own test binary: RSS is per process).

mod common;

use common::*;

fn rss_kib() -> u64 {
    let s = std::fs::read_to_string("/proc/self/statm").expect("/proc/self/statm");
    let pages: u64 = s.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4
}

#[test]
fn ten_thousand_instantiate_free_cycles_keep_memory_flat() {
    // Keep the library loaded: the fmi crate opens (and on drop closes) it per instance.
    let _keep = fmi::traits::FmiImport::binding(shared_import(), vars::MODEL_IDENTIFIER)
        .expect("load the FMU binary");
    let cycle = |i: usize| {
        if i.is_multiple_of(2) {
            drop(cs("mem"));
        } else {
            drop(me("mem"));
        }
    };
    // Warm up (allocator pools, lazily built tables), then measure.
    for i in 0..1000 {
        cycle(i);
    }
    // Also instances that built and ran a simulation.
    for _ in 0..50 {
        let mut inst = cs("mem_run");
        init(&mut inst, 0.0, None);
        fmi::fmi2::instance::CoSimulation::do_step(&inst, 0.0, 0.01, true).unwrap();
    }
    let before = rss_kib();
    let t0 = std::time::Instant::now();
    for i in 0..10_000 {
        cycle(i);
    }
    for _ in 0..200 {
        let mut inst = cs("mem_run");
        init(&mut inst, 0.0, None);
        fmi::fmi2::instance::CoSimulation::do_step(&inst, 0.0, 0.01, true).unwrap();
    }
    let after = rss_kib();
    eprintln!(
        "{:.1} us per instantiate/free",
        t0.elapsed().as_secs_f64() / 10_200.0 * 1e6
    );
    eprintln!("RSS before {before} KiB, after {after} KiB");
    assert!(
        after <= before + 2048,
        "memory grew by {} KiB over 10,200 instantiate/free cycles",
        after - before
    );
}
