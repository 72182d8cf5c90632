//! Model metadata every VES FMU shares: authorship and licence, the layer's log categories,
//! SI unit definitions by name, and the co-simulation-only capability set of the rig FMUs.

use ves_modeldescription::{
    BaseUnit, CoSimulationCaps, DefaultExperiment, FmuMeta, LogCategory, Unit,
};

use crate::logger::LOG_CATEGORIES;

/// Metadata with the fields every VES FMU has in common: `modelName` = `modelIdentifier` =
/// `model_identifier`, the description, author "VES project", `version` and `generationTool`
/// = "`crate_name` `version`", licence MIT OR Apache-2.0, the log categories of the layer
/// ([`LOG_CATEGORIES`]); both interfaces with the default capabilities, no units.
pub fn ves_meta(
    model_identifier: &str,
    description: &str,
    crate_name: &str,
    version: &str,
) -> FmuMeta {
    let mut m = FmuMeta::new(model_identifier, model_identifier);
    m.description = description.into();
    m.author = "VES project".into();
    m.version = version.into();
    m.license = "MIT OR Apache-2.0".into();
    m.generation_tool = format!("{crate_name} {version}");
    m.log_categories = LOG_CATEGORIES
        .iter()
        .map(|(n, d)| LogCategory::new(*n, *d))
        .collect();
    m
}

/// A co-simulation-only FMU ([`ves_meta`] plus): no model exchange; variable communication
/// steps, in-memory FMU state (get/set) but no serialization, no directional derivatives; the
/// SI `units` by name ([`units`]); the default experiment `(start, stop, step)`.
pub fn co_simulation_only_meta(
    model_identifier: &str,
    description: &str,
    crate_name: &str,
    version: &str,
    unit_names: &[&str],
    default_experiment: (f64, f64, f64),
) -> FmuMeta {
    let mut m = ves_meta(model_identifier, description, crate_name, version);
    m.model_exchange = None;
    m.co_simulation = Some(CoSimulationCaps {
        can_handle_variable_communication_step_size: true,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: false,
        provides_directional_derivative: false,
        ..CoSimulationCaps::default()
    });
    m.unit_definitions = units(unit_names);
    let (start, stop, step) = default_experiment;
    m.default_experiment = Some(DefaultExperiment {
        start_time: Some(start),
        stop_time: Some(stop),
        tolerance: None,
        step_size: Some(step),
    });
    m
}

/// The SI definition of a unit name used by the workspace's tables, `None` if unknown.
pub fn si_unit(name: &str) -> Option<Unit> {
    let b = BaseUnit::default;
    let base = match name {
        "A" => BaseUnit { a: 1, ..b() },
        "V" => BaseUnit {
            kg: 1,
            m: 2,
            s: -3,
            a: -1,
            ..b()
        },
        "J" | "N.m" => BaseUnit {
            kg: 1,
            m: 2,
            s: -2,
            ..b()
        },
        "W" => BaseUnit {
            kg: 1,
            m: 2,
            s: -3,
            ..b()
        },
        "N" => BaseUnit {
            kg: 1,
            m: 1,
            s: -2,
            ..b()
        },
        "N.m2" => BaseUnit {
            kg: 1,
            m: 3,
            s: -2,
            ..b()
        },
        "N/m" => BaseUnit {
            kg: 1,
            s: -2,
            ..b()
        },
        "N.s/m" => BaseUnit {
            kg: 1,
            s: -1,
            ..b()
        },
        // Per metre of length: the wall law of the endoscope.
        "N/m2" => BaseUnit {
            kg: 1,
            m: -1,
            s: -2,
            ..b()
        },
        "N.s/m2" => BaseUnit {
            kg: 1,
            m: -1,
            s: -1,
            ..b()
        },
        "kg" => BaseUnit { kg: 1, ..b() },
        "m" => BaseUnit { m: 1, ..b() },
        "m/s" => BaseUnit { m: 1, s: -1, ..b() },
        "rad" => BaseUnit { rad: 1, ..b() },
        "rad/s" => BaseUnit {
            rad: 1,
            s: -1,
            ..b()
        },
        "s" => BaseUnit { s: 1, ..b() },
        _ => return None,
    };
    Some(Unit::new(name, base))
}

/// SI unit definitions for `names`, in the given order.
///
/// # Panics
/// On a name [`si_unit`] does not know (a programming error in a table, caught by its tests).
pub fn units(names: &[&str]) -> Vec<Unit> {
    names
        .iter()
        .map(|n| si_unit(n).unwrap_or_else(|| panic!("no SI definition for unit {n}")))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_and_cs_only_meta() {
        assert_eq!(units(&["N", "m"]).len(), 2);
        assert!(si_unit("furlong").is_none());
        let m = co_simulation_only_meta("X", "d", "x-fmu", "1.0", &["s"], (0.0, 1.0, 1e-3));
        assert!(m.model_exchange.is_none());
        let cs = m.co_simulation.unwrap();
        assert!(cs.can_get_and_set_fmu_state && !cs.can_serialize_fmu_state);
        assert_eq!(m.generation_tool, "x-fmu 1.0");
        assert_eq!(m.log_categories.len(), LOG_CATEGORIES.len());
    }
}
