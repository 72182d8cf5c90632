//! A VES-like fixture table shared by the integration tests.
#![allow(dead_code)]

use ves_modeldescription::*;

pub fn real(start: Option<f64>, unit: Option<&str>) -> VarType {
    VarType::Real {
        start,
        unit: unit.map(str::to_owned),
        min: None,
        max: None,
        nominal: None,
        derivative_of: None,
    }
}

pub fn var(
    name: &str,
    vr: u32,
    causality: Causality,
    variability: Variability,
    initial: Option<Initial>,
    ty: VarType,
) -> VarSpec {
    VarSpec {
        name: name.to_owned(),
        value_reference: vr,
        causality,
        variability,
        initial,
        ty,
        description: format!("the {name}"),
        dependencies: None,
    }
}

pub fn deps(mut v: VarSpec, d: &[&str]) -> VarSpec {
    v.dependencies = Some(d.iter().map(|s| s.to_string()).collect());
    v
}

pub fn meta() -> FmuMeta {
    let mut m = FmuMeta::new("VES endoscope", "ves");
    m.description = "Virtual endoscope in a colon".into();
    m.author = "VES project".into();
    m.version = "0.1.0".into();
    m.generation_tool = "ves-modeldescription".into();
    m.number_of_event_indicators = 1;
    m.unit_definitions = vec![
        Unit::new(
            "m",
            BaseUnit {
                m: 1,
                ..BaseUnit::default()
            },
        ),
        Unit::new(
            "m/s",
            BaseUnit {
                m: 1,
                s: -1,
                ..BaseUnit::default()
            },
        ),
        Unit::new(
            "s",
            BaseUnit {
                s: 1,
                ..BaseUnit::default()
            },
        ),
        Unit::new(
            "kg",
            BaseUnit {
                kg: 1,
                ..BaseUnit::default()
            },
        ),
        Unit::new(
            "N",
            BaseUnit {
                kg: 1,
                m: 1,
                s: -2,
                ..BaseUnit::default()
            },
        ),
        Unit {
            name: "deg".into(),
            base_unit: Some(BaseUnit {
                rad: 1,
                factor: std::f64::consts::PI / 180.0,
                ..BaseUnit::default()
            }),
            display_units: vec![],
        },
        Unit {
            name: "rad".into(),
            base_unit: Some(BaseUnit {
                rad: 1,
                ..BaseUnit::default()
            }),
            display_units: vec![DisplayUnit {
                name: "deg".into(),
                factor: 180.0 / std::f64::consts::PI,
                offset: 0.0,
            }],
        },
    ];
    m.type_definitions = vec![SimpleType {
        name: "Force".into(),
        description: Some("a force".into()),
        kind: SimpleTypeKind::Real(RealTypeDef {
            quantity: Some("Force".into()),
            unit: Some("N".into()),
            ..RealTypeDef::default()
        }),
    }];
    m.default_experiment = Some(DefaultExperiment {
        start_time: Some(0.0),
        stop_time: Some(10.0),
        tolerance: Some(1e-6),
        step_size: Some(1e-3),
    });
    m
}

/// time, parameters, an input, two states with derivatives, outputs, a calculated
/// parameter and one variable of each non-Real base type.
pub fn table() -> Vec<VarSpec> {
    use Causality::*;
    use Variability::*;
    let mut x = var(
        "insertion_depth",
        2,
        Local,
        Continuous,
        Some(Initial::Exact),
        real(Some(0.05), Some("m")),
    );
    x.description = "Insertion depth <x> & \"depth\"\nsecond line".into();
    let mut der_x = var(
        "der(insertion_depth)",
        3,
        Local,
        Continuous,
        None,
        real(None, Some("m/s")),
    );
    if let VarType::Real { derivative_of, .. } = &mut der_x.ty {
        *derivative_of = Some(2);
    }
    let v = var(
        "velocity",
        4,
        Local,
        Continuous,
        Some(Initial::Approx),
        real(Some(0.0), Some("m/s")),
    );
    let mut der_v = var(
        "der(velocity)",
        5,
        Local,
        Continuous,
        None,
        real(None, None),
    );
    if let VarType::Real { derivative_of, .. } = &mut der_v.ty {
        *derivative_of = Some(4);
    }
    let mut mass = var(
        "mass",
        6,
        Parameter,
        Fixed,
        None,
        real(Some(0.25), Some("kg")),
    );
    if let VarType::Real {
        min, max, nominal, ..
    } = &mut mass.ty
    {
        *min = Some(1e-3);
        *max = Some(1e3);
        *nominal = Some(0.1);
    }
    vec![
        var(
            "time",
            0,
            Independent,
            Continuous,
            None,
            real(None, Some("s")),
        ),
        var(
            "motor_force",
            1,
            Input,
            Continuous,
            None,
            real(Some(0.0), Some("N")),
        ),
        x,
        deps(der_x, &["velocity"]),
        v,
        deps(der_v, &["motor_force", "insertion_depth", "velocity"]),
        mass,
        var(
            "stiffness",
            7,
            Parameter,
            Tunable,
            Some(Initial::Exact),
            real(Some(1.5e4), None),
        ),
        deps(
            var(
                "tip_position[1]",
                8,
                Output,
                Continuous,
                None,
                real(None, Some("m")),
            ),
            &["insertion_depth"],
        ),
        deps(
            var(
                "tip_position[2]",
                9,
                Output,
                Continuous,
                None,
                real(None, Some("m")),
            ),
            &[],
        ),
        var(
            "tip_position[3]",
            10,
            Output,
            Continuous,
            None,
            real(None, Some("m")),
        ),
        deps(
            var(
                "mass_inv",
                11,
                CalculatedParameter,
                Fixed,
                None,
                real(None, None),
            ),
            &["mass"],
        ),
        var(
            "contact_count",
            0,
            Output,
            Discrete,
            Some(Initial::Exact),
            VarType::Integer {
                start: Some(0),
                min: Some(0),
                max: None,
            },
        ),
        var(
            "in_contact",
            0,
            Local,
            Discrete,
            None,
            VarType::Boolean { start: None },
        ),
        var(
            "scenario",
            0,
            Parameter,
            Fixed,
            None,
            VarType::String {
                start: Some("straight colon".into()),
            },
        ),
    ]
}

pub fn index_of(vars: &[VarSpec], name: &str) -> u32 {
    vars.iter().position(|v| v.name == name).unwrap() as u32 + 1
}
