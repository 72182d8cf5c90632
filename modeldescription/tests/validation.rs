//! Table validation: one test per error class; each error names the variable.
mod common;

use common::*;
use ves_modeldescription::*;
use Causality::*;
use Variability::*;

fn err(vars: &[VarSpec]) -> Error {
    ModelDescription::from_table(&meta(), vars).unwrap_err()
}

fn assert_names(e: &Error, name: &str) {
    let msg = e.to_string();
    assert!(
        msg.contains(&format!("`{name}`")),
        "message does not name `{name}`: {msg}"
    );
}

#[test]
fn fixture_is_valid() {
    ModelDescription::from_table(&meta(), &table()).unwrap();
}

#[test]
fn duplicate_name() {
    let mut vars = table();
    let mut dup = vars[6].clone();
    dup.value_reference = 99;
    vars.push(dup);
    let e = err(&vars);
    assert!(
        matches!(&e, Error::DuplicateName { name } if name == "mass"),
        "{e}"
    );
    assert_names(&e, "mass");
}

#[test]
fn duplicate_value_reference() {
    let mut vars = table();
    // Same VR as `mass` (Real 6).
    vars.push(var(
        "other",
        6,
        Parameter,
        Fixed,
        None,
        real(Some(1.0), None),
    ));
    let e = err(&vars);
    assert!(
        matches!(&e, Error::DuplicateValueReference { name, other, base_type: BaseType::Real, value_reference: 6 }
            if name == "other" && other == "mass"),
        "{e}"
    );
    assert_names(&e, "other");
    // The same VR in a different base type is fine (the fixture has Integer/Boolean/String VR 0).
    ModelDescription::from_table(&meta(), &table()).unwrap();
}

#[test]
fn bad_causality_variability_combination() {
    let mut vars = table();
    vars.push(var(
        "p",
        50,
        Parameter,
        Continuous,
        None,
        real(Some(1.0), None),
    ));
    let e = err(&vars);
    assert!(
        matches!(&e, Error::IllegalCausalityVariability { name, causality: Parameter, variability: Continuous } if name == "p"),
        "{e}"
    );
    assert_names(&e, "p");

    for (c, v) in [
        (Input, Fixed),
        (Output, Tunable),
        (Independent, Discrete),
        (CalculatedParameter, Continuous),
        (Input, Constant),
    ] {
        let vars = vec![var("z", 0, c, v, None, real(Some(1.0), None))];
        assert!(
            matches!(err(&vars), Error::IllegalCausalityVariability { .. }),
            "{c}/{v} must be rejected"
        );
    }
}

#[test]
fn bad_initial() {
    // Parameters must be exact.
    let vars = vec![var(
        "p",
        0,
        Parameter,
        Fixed,
        Some(Initial::Calculated),
        real(None, None),
    )];
    let e = err(&vars);
    assert!(
        matches!(
            &e,
            Error::IllegalInitial {
                initial: Some(Initial::Calculated),
                ..
            }
        ),
        "{e}"
    );
    assert_names(&e, "p");
    // Inputs have no initial.
    let vars = vec![var(
        "u",
        0,
        Input,
        Continuous,
        Some(Initial::Exact),
        real(Some(0.0), None),
    )];
    assert!(matches!(err(&vars), Error::IllegalInitial { .. }));
    // Independent has no initial.
    let vars = vec![var(
        "t",
        0,
        Independent,
        Continuous,
        Some(Initial::Exact),
        real(None, None),
    )];
    assert!(matches!(err(&vars), Error::IllegalInitial { .. }));
    // Calculated parameters are approx/calculated, never exact.
    let vars = vec![var(
        "c",
        0,
        CalculatedParameter,
        Fixed,
        Some(Initial::Exact),
        real(Some(1.0), None),
    )];
    assert!(matches!(err(&vars), Error::IllegalInitial { .. }));
}

#[test]
fn start_value_rules() {
    // Input without start.
    let e = err(&[var("u", 0, Input, Continuous, None, real(None, None))]);
    assert!(
        matches!(&e, Error::MissingStart { name, .. } if name == "u"),
        "{e}"
    );
    // Independent with start.
    let e = err(&[var(
        "t",
        0,
        Independent,
        Continuous,
        None,
        real(Some(0.0), None),
    )]);
    assert!(
        matches!(&e, Error::UnexpectedStart { name, .. } if name == "t"),
        "{e}"
    );
    // Parameter (exact by default) without start.
    let e = err(&[var("p", 0, Parameter, Fixed, None, real(None, None))]);
    assert!(matches!(&e, Error::MissingStart { .. }), "{e}");
    // Calculated output with start.
    let e = err(&[var("y", 0, Output, Continuous, None, real(Some(1.0), None))]);
    assert!(matches!(&e, Error::UnexpectedStart { .. }), "{e}");
}

#[test]
fn continuous_non_real() {
    let e = err(&[var(
        "n",
        0,
        Local,
        Continuous,
        None,
        VarType::Integer {
            start: None,
            min: None,
            max: None,
        },
    )]);
    assert!(
        matches!(
            &e,
            Error::ContinuousNonReal {
                base_type: BaseType::Integer,
                ..
            }
        ),
        "{e}"
    );
    assert_names(&e, "n");
}

#[test]
fn undeclared_unit() {
    let mut vars = table();
    vars.push(var(
        "w",
        60,
        Output,
        Continuous,
        None,
        real(None, Some("furlong")),
    ));
    let e = err(&vars);
    assert!(
        matches!(&e, Error::UndeclaredUnit { name, unit } if name == "w" && unit == "furlong"),
        "{e}"
    );
    assert_names(&e, "w");

    // ... also for type definitions.
    let mut m = meta();
    if let SimpleTypeKind::Real(r) = &mut m.type_definitions[0].kind {
        r.unit = Some("lbf".into());
    }
    let e = ModelDescription::from_table(&m, &table()).unwrap_err();
    assert!(
        matches!(&e, Error::UndeclaredUnit { name, .. } if name == "Force"),
        "{e}"
    );
}

#[test]
fn unknown_dependency() {
    let mut vars = table();
    vars[8].dependencies = Some(vec!["insertion_depth".into(), "no_such_var".into()]);
    let e = err(&vars);
    assert!(
        matches!(&e, Error::UnknownDependency { name, dependency } if name == "tip_position[1]" && dependency == "no_such_var"),
        "{e}"
    );
    assert_names(&e, "tip_position[1]");
}

#[test]
fn illegal_dependency_of_an_output() {
    // Outputs may depend on inputs, states and time, not on parameters.
    let mut vars = table();
    vars[8].dependencies = Some(vec!["mass".into()]);
    let e = err(&vars);
    assert!(
        matches!(&e, Error::IllegalDependency { name, dependency, .. } if name == "tip_position[1]" && dependency == "mass"),
        "{e}"
    );
    // Time and inputs are fine.
    vars[8].dependencies = Some(vec!["time".into(), "motor_force".into()]);
    ModelDescription::from_table(&meta(), &vars).unwrap();
}

#[test]
fn invalid_derivative() {
    let mut vars = table();
    if let VarType::Real { derivative_of, .. } = &mut vars[3].ty {
        *derivative_of = Some(777);
    }
    let e = err(&vars);
    assert!(
        matches!(&e, Error::InvalidDerivative { name, .. } if name == "der(insertion_depth)"),
        "{e}"
    );

    // Two derivatives of the same state.
    let mut vars = table();
    if let VarType::Real { derivative_of, .. } = &mut vars[5].ty {
        *derivative_of = Some(2);
    }
    assert!(matches!(err(&vars), Error::InvalidDerivative { .. }));
}

#[test]
fn bounds() {
    let mut vars = table();
    if let VarType::Real { start, .. } = &mut vars[6].ty {
        *start = Some(1e4); // max is 1e3
    }
    let e = err(&vars);
    assert!(
        matches!(&e, Error::InvalidBounds { name, .. } if name == "mass"),
        "{e}"
    );
}

#[test]
fn names_and_meta() {
    let e = err(&[var(
        "1bad",
        0,
        Parameter,
        Fixed,
        None,
        real(Some(1.0), None),
    )]);
    assert!(
        matches!(&e, Error::InvalidName { name, .. } if name == "1bad"),
        "{e}"
    );
    assert!(matches!(err(&[]), Error::EmptyTable));

    let mut m = meta();
    m.model_identifier = "ves-fmu".into();
    assert!(matches!(
        ModelDescription::from_table(&m, &table()),
        Err(Error::InvalidMeta {
            field: "model_identifier",
            ..
        })
    ));
    let mut m = meta();
    m.model_exchange = None;
    m.co_simulation = None;
    assert!(matches!(
        ModelDescription::from_table(&m, &table()),
        Err(Error::NoInterface)
    ));
    let mut m = meta();
    m.unit_definitions.push(m.unit_definitions[0].clone());
    assert!(matches!(
        ModelDescription::from_table(&m, &table()),
        Err(Error::DuplicateDefinition { what: "unit", .. })
    ));
    let mut vars = table();
    vars.push(var(
        "time2",
        70,
        Independent,
        Continuous,
        None,
        real(None, None),
    ));
    assert!(matches!(err(&vars), Error::MultipleIndependent { .. }));

    let mut m = meta();
    m.default_experiment = Some(DefaultExperiment {
        step_size: Some(0.0),
        ..DefaultExperiment::default()
    });
    assert!(matches!(
        ModelDescription::from_table(&m, &table()),
        Err(Error::InvalidMeta {
            field: "default_experiment",
            ..
        })
    ));
}
