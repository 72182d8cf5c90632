//! 10,000 instantiate/free cycles must not grow the resident set (own test binary, so other
//! tests' allocations do not disturb the measurement).
#![allow(unsafe_code)]

mod common;

use common::*;

fn rss_kib() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    s.lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmRSS")
}

fn cycle(n: usize, guid: &str) {
    for k in 0..n {
        let kind = if k % 2 == 0 { CS } else { ME };
        let i = Inst::try_new(kind, "rss", guid, false).expect("instantiate");
        assert_eq!(i.setup(Some(1.0)), OK);
        assert_eq!(i.enter_init(), OK);
        assert_eq!(i.get_string(vr::LABEL), "oscillator");
        let mut s = std::ptr::null_mut();
        // SAFETY: live instance; the state is left for fmi2FreeInstance to free.
        assert_eq!(unsafe { fmu().fmi2GetFMUstate(i.c, &mut s) }, OK);
        assert_eq!(i.exit_init(), OK);
        if kind == CS {
            assert_eq!(i.step(0.0, 0.01), OK);
        }
        // an error path too (logged message, Error state)
        assert_eq!(i.set_real(vr::U, f64::NAN), ERROR);
    }
}

#[test]
fn ten_thousand_instantiate_free_cycles_keep_rss_flat() {
    let guid = guid();
    // first instance: check that the error path really logs, then stop storing messages so
    // that the test's own log buffer does not count as growth
    cycle(1, &guid);
    assert!(has_message("rss", "value NaN is not finite"));
    set_capture(false);
    cycle(500, &guid); // warm-up: allocator pools, log buffers, lazily built tables
    let before = rss_kib();
    cycle(10_000, &guid);
    let after = rss_kib();
    eprintln!("VmRSS before {before} kB, after {after} kB");
    assert!(
        after <= before + 4 * 1024,
        "RSS grew from {before} kB to {after} kB over 10,000 cycles"
    );
}
