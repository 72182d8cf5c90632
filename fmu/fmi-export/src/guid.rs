//! A stable GUID derived from the variable table.
//!
//! Local stand-in, written before `ves-modeldescription` had a GUID. Real FMUs should return
//! `ves_modeldescription::ModelDescription::from_table(&meta, vars)?.guid()` (cached in a
//! `OnceLock`) from [`crate::FmuModel::guid`], so that the XML and the binary share one
//! implementation; this hash is kept for test fixtures that have no `FmuMeta`. The hash
//! covers every field of every row (names, value references, causality, variability, initial,
//! type, start/min/max/nominal as exact bit patterns, units, descriptions, dependencies), so any
//! change of the table changes the GUID; it does not depend on the Rust version or platform.

use ves_modeldescription::table::{Causality, Initial, VarSpec, VarType, Variability};

struct Hasher128 {
    a: u64,
    b: u64,
}

impl Hasher128 {
    fn new() -> Self {
        // FNV-1a offset basis, and a second arbitrary basis for the other half.
        Self {
            a: 0xcbf2_9ce4_8422_2325,
            b: 0x6c62_272e_07bb_0142,
        }
    }
    fn bytes(&mut self, data: &[u8]) {
        const P: u64 = 0x0000_0100_0000_01b3;
        for &x in data {
            self.a = (self.a ^ x as u64).wrapping_mul(P);
            self.b = (self.b ^ (x as u64).rotate_left(3) ^ 0xa5).wrapping_mul(P);
        }
    }
    fn tag(&mut self, t: u8) {
        self.bytes(&[t]);
    }
    fn str(&mut self, s: &str) {
        self.bytes(&(s.len() as u64).to_le_bytes());
        self.bytes(s.as_bytes());
    }
    fn opt_f64(&mut self, v: Option<f64>) {
        match v {
            None => self.tag(0),
            Some(v) => {
                self.tag(1);
                self.bytes(&v.to_bits().to_le_bytes());
            }
        }
    }
    fn opt_i64(&mut self, v: Option<i64>) {
        match v {
            None => self.tag(0),
            Some(v) => {
                self.tag(1);
                self.bytes(&v.to_le_bytes());
            }
        }
    }
    fn opt_str(&mut self, v: Option<&str>) {
        match v {
            None => self.tag(0),
            Some(s) => {
                self.tag(1);
                self.str(s);
            }
        }
    }
    fn finish(&self) -> [u8; 16] {
        // final avalanche (splitmix64 finaliser) of each half
        fn mix(mut z: u64) -> u64 {
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        }
        let mut out = [0u8; 16];
        out[..8].copy_from_slice(&mix(self.a ^ self.b.rotate_left(17)).to_be_bytes());
        out[8..].copy_from_slice(&mix(self.b ^ self.a.rotate_left(29)).to_be_bytes());
        out
    }
}

fn causality_tag(c: Causality) -> u8 {
    match c {
        Causality::Parameter => 1,
        Causality::CalculatedParameter => 2,
        Causality::Input => 3,
        Causality::Output => 4,
        Causality::Local => 5,
        Causality::Independent => 6,
    }
}

fn variability_tag(v: Variability) -> u8 {
    match v {
        Variability::Constant => 1,
        Variability::Fixed => 2,
        Variability::Tunable => 3,
        Variability::Discrete => 4,
        Variability::Continuous => 5,
    }
}

fn initial_tag(i: Option<Initial>) -> u8 {
    match i {
        None => 0,
        Some(Initial::Exact) => 1,
        Some(Initial::Approx) => 2,
        Some(Initial::Calculated) => 3,
    }
}

/// GUID of a table, formatted `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` (lower-case hex).
/// `salt` lets a model mix in anything else that must invalidate old binaries (e.g. the model
/// identifier and a model version); pass `""` for none.
pub fn guid_from_table(salt: &str, table: &[VarSpec]) -> String {
    let mut h = Hasher128::new();
    h.str("ves-guid-v1");
    h.str(salt);
    h.bytes(&(table.len() as u64).to_le_bytes());
    for v in table {
        h.str(&v.name);
        h.bytes(&v.value_reference.to_le_bytes());
        h.tag(causality_tag(v.causality));
        h.tag(variability_tag(v.variability));
        h.tag(initial_tag(v.initial));
        match &v.ty {
            VarType::Real {
                start,
                unit,
                min,
                max,
                nominal,
                derivative_of,
            } => {
                h.tag(b'R');
                h.opt_f64(*start);
                h.opt_str(unit.as_deref());
                h.opt_f64(*min);
                h.opt_f64(*max);
                h.opt_f64(*nominal);
                h.opt_i64(derivative_of.map(i64::from));
            }
            VarType::Integer { start, min, max } => {
                h.tag(b'I');
                h.opt_i64(start.map(i64::from));
                h.opt_i64(min.map(i64::from));
                h.opt_i64(max.map(i64::from));
            }
            VarType::Boolean { start } => {
                h.tag(b'B');
                h.opt_i64(start.map(i64::from));
            }
            VarType::String { start } => {
                h.tag(b'S');
                h.opt_str(start.as_deref());
            }
        }
        h.str(&v.description);
        match &v.dependencies {
            None => h.tag(0),
            Some(d) => {
                h.tag(1);
                h.bytes(&(d.len() as u64).to_le_bytes());
                for n in d {
                    h.str(n);
                }
            }
        }
    }
    let b = h.finish();
    let hex: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(name: &str, start: f64) -> VarSpec {
        VarSpec {
            name: name.into(),
            value_reference: 0,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: None,
            ty: VarType::Real {
                start: Some(start),
                unit: None,
                min: None,
                max: None,
                nominal: None,
                derivative_of: None,
            },
            description: String::new(),
            dependencies: None,
        }
    }

    #[test]
    fn stable_and_sensitive() {
        let t = vec![row("k", 1.0)];
        let g = guid_from_table("", &t);
        assert_eq!(g, guid_from_table("", &t.clone()));
        assert_eq!(g.len(), 38);
        assert!(g.starts_with('{') && g.ends_with('}'));
        assert_ne!(g, guid_from_table("", &[row("k", 2.0)]));
        assert_ne!(g, guid_from_table("", &[row("K", 1.0)]));
        assert_ne!(g, guid_from_table("x", &t));
        let mut d = t.clone();
        d[0].dependencies = Some(vec![]);
        assert_ne!(g, guid_from_table("", &d));
    }

    #[test]
    fn known_value() {
        // Pin the algorithm: a change here invalidates every shipped FMU's GUID.
        assert_eq!(guid_from_table("", &[row("k", 1.0)]), PINNED_K);
        let g = guid_from_table("", &[]);
        assert_eq!(g, PINNED_EMPTY, "GUID algorithm changed");
    }

    const PINNED_K: &str = "{9c3c0d34-5184-64a3-8fa9-26d7d22061ec}";
    const PINNED_EMPTY: &str = "{eddc94b4-1108-30bb-7719-8b82c01ce244}";
}
