//! `ves linearize`: the discrete-time linear model of the endoscope at an operating point of a
//! scenario run ([`ves_physics::linearize`]), written as JSON, NumPy `.npz` or MATLAB `.mat`.
//!
//! The run goes to `--at` with the scenario's own drive (programs or the scripted expert);
//! the operating point is the state there with the inputs of its last step held. Inputs and
//! outputs are named as the VesEndoscope FMU's variables, units from the FMU's variable table.
//!
//! Files (all carry the same data; matrices row-major in JSON, as arrays in `.npz`/`.mat`):
//! `dt` [s], `time` [s], `A` (n×n), `B` (n×m), `C` (p×n), `D` (p×m), `u0` (m), `y0` (p),
//! `x0` (n), `inputs`/`outputs` (names), `input_units`/`output_units`.
//! With `--rig`: the plant of VesRigSystem's controller slot — the rig's model
//! ([`ves_device_bridge::linear`]) beside the endoscope's, driven by force as the system
//! drives it, at the system's communication step; names `Rig.<variable>` and
//! `Endoscope.<variable>`, A block-diagonal (the file's `blocks` give the state counts),
//! plus `notes` on the operating point.
//! `.npz`: one `.npy` per name (little-endian float64; names as fixed-width unicode), zip
//! as `numpy.savez` writes it. `.mat`: MATLAB level-5 MAT-file, double matrices and char
//! matrices (names padded with spaces), readable by `scipy.io.loadmat` and MATLAB.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use nalgebra::DMatrix;
use ves_device_bridge::linear::{linearize_rig, RigLinearModel, RigOperatingPoint};
use ves_fmi_export::VarType;
use ves_physics::linearize::{linearize, LinearModel};
use ves_physics::{DriveInputs, DriveMode, Runner, Scenario};

/// Arguments of `ves linearize`.
#[derive(clap::Args)]
pub struct LinearizeArgs {
    /// Scenario TOML file; omitted = the embedded case of --case.
    scenario: Option<PathBuf>,
    /// Embedded case (`ves scenario list`) when no file is given.
    #[arg(long)]
    case: Option<String>,
    /// Time of the operating point [s] (rounded to the scenario's step grid).
    #[arg(long)]
    at: f64,
    /// Inputs, comma-separated FMU input names (default: insertion_depth,roll_angle when
    /// motion-driven; thrust_force,twist_torque when force-driven).
    #[arg(long, value_delimiter = ',')]
    inputs: Vec<String>,
    /// Outputs, comma-separated FMU Real output names (default: handle_force,handle_torque
    /// when motion-driven, insertion_depth_actual,roll_angle_actual when force-driven, then
    /// tip_position[1..3]).
    #[arg(long, value_delimiter = ',')]
    outputs: Vec<String>,
    /// Output file: .json, .npz or .mat.
    #[arg(long, default_value = "model.json")]
    out: PathBuf,
    /// The plant of the rig system's controller slot instead: the rig (VesRig) beside the
    /// force-driven endoscope, at the system's communication step (see the module docs).
    #[arg(long)]
    rig: bool,
    /// Rig configuration TOML for --rig (default: the embedded rig.toml).
    #[arg(long, requires = "rig")]
    rig_config: Option<PathBuf>,
}

/// Runs the command.
pub fn run(a: &LinearizeArgs) -> Result<()> {
    let sc = crate::run_cmd::load_scenario(a.scenario.as_deref(), a.case.as_deref())?;
    if !(a.at.is_finite() && a.at >= 0.0 && a.at <= sc.duration) {
        bail!(
            "--at {} s is outside the scenario's run [0, {}] s",
            a.at,
            sc.duration
        );
    }
    let ext = a
        .out
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if !matches!(ext.as_str(), "json" | "npz" | "mat") {
        bail!(
            "--out {}: the file must end in .json, .npz or .mat",
            a.out.display()
        );
    }
    let scenario = a.scenario.as_ref().map_or_else(
        || format!("case {}", a.case.as_deref().unwrap_or("adult")),
        |p| p.display().to_string(),
    );
    let file = if a.rig {
        rig_system(a, &sc, scenario)?
    } else {
        endoscope(a, &sc, scenario)?
    };
    match ext.as_str() {
        "json" => write_json(&file, &a.out)?,
        "npz" => write_npz(&file, &a.out)?,
        _ => write_mat(&file, &a.out)?,
    }
    print_summary(&file, &a.out);
    Ok(())
}

/// Indices into [`DriveInputs::NAMES`] of input names.
fn drive_inputs(names: &[String]) -> Result<Vec<usize>> {
    names
        .iter()
        .map(|n| {
            DriveInputs::NAMES
                .iter()
                .position(|x| x == n)
                .with_context(|| {
                    format!(
                        "unknown input \"{n}\" (inputs: {})",
                        DriveInputs::NAMES.join(", ")
                    )
                })
        })
        .collect()
}

/// Runs the scenario to the operating point at `at`; also returns the insertion speed over
/// its last step [m/s].
fn run_to(sc: &Scenario, at: f64) -> Result<(Runner, f64)> {
    let h = sc.internal_step;
    let mut runner = Runner::new(sc)?;
    let steps = (at / h).round() as u64;
    let mut speed = 0.0;
    for _ in 0..steps {
        if runner.done() {
            break;
        }
        let before = runner.sim.insertion_depth();
        runner
            .step()
            .with_context(|| format!("running to the operating point (t = {at} s)"))?;
        speed = (runner.sim.insertion_depth() - before) / h;
    }
    Ok((runner, speed))
}

/// The endoscope's model (no --rig).
fn endoscope(a: &LinearizeArgs, sc: &Scenario, scenario: String) -> Result<LinearFile> {
    let motion = sc.drive.mode == DriveMode::Motion;
    let inputs: Vec<String> = if a.inputs.is_empty() {
        let d: [&str; 2] = if motion {
            ["insertion_depth", "roll_angle"]
        } else {
            ["thrust_force", "twist_torque"]
        };
        d.map(String::from).to_vec()
    } else {
        a.inputs.clone()
    };
    let input_idx = drive_inputs(&inputs)?;
    let outputs: Vec<String> = if a.outputs.is_empty() {
        let first: [&str; 2] = if motion {
            ["handle_force", "handle_torque"]
        } else {
            ["insertion_depth_actual", "roll_angle_actual"]
        };
        first
            .into_iter()
            .chain(["tip_position[1]", "tip_position[2]", "tip_position[3]"])
            .map(String::from)
            .collect()
    } else {
        a.outputs.clone()
    };
    let (mut runner, _) = run_to(sc, a.at)?;
    let u0 = runner.sim.state().drive;
    let model = linearize(&mut runner.sim, sc.internal_step, &u0, &input_idx, &outputs)?;
    Ok(LinearFile::endoscope(scenario, inputs, model))
}

/// Inputs of the --rig model: the controller slot's outputs that drive the plant, and the
/// hand on the rig (exogenous), as `Element.variable` of VesRigSystem.
const RIG_SYSTEM_INPUTS: [&str; 6] = [
    "Rig.motor_voltage[1]",
    "Rig.motor_voltage[2]",
    "Rig.hand_force[1]",
    "Rig.hand_force[2]",
    "Endoscope.thrust_force",
    "Endoscope.twist_torque",
];

/// Default outputs of the --rig model: the controller slot's inputs, then the rig's true
/// scope motion and roller force.
const RIG_SYSTEM_OUTPUTS: [&str; 13] = [
    "Rig.encoder_counts[1]",
    "Rig.encoder_counts[2]",
    "Rig.force_raw[1]",
    "Rig.force_raw[2]",
    "Rig.force_raw[3]",
    "Rig.force_raw[4]",
    "Rig.force_raw[5]",
    "Rig.force_raw[6]",
    "Endoscope.insertion_depth_actual",
    "Endoscope.roll_angle_actual",
    "Rig.scope_depth",
    "Rig.scope_velocity",
    "Rig.scope_force",
];

/// The plant of the controller slot (--rig): the rig and the force-driven endoscope, side by
/// side (every connection of VesRigSystem goes through the controller, so the plant is
/// block-diagonal), at the system's communication step.
fn rig_system(a: &LinearizeArgs, sc: &Scenario, scenario: String) -> Result<LinearFile> {
    let cfg = crate::rig_cmd::load_rig(a.rig_config.as_deref())?;
    let dt = 1.0 / cfg.servo.rate_hz;
    let inputs: Vec<String> = if a.inputs.is_empty() {
        RIG_SYSTEM_INPUTS.map(String::from).to_vec()
    } else {
        for n in &a.inputs {
            if !RIG_SYSTEM_INPUTS.contains(&n.as_str()) {
                bail!(
                    "unknown --rig input \"{n}\" (inputs: {})",
                    RIG_SYSTEM_INPUTS.join(", ")
                );
            }
        }
        a.inputs.clone()
    };
    let outputs: Vec<String> = if a.outputs.is_empty() {
        RIG_SYSTEM_OUTPUTS.map(String::from).to_vec()
    } else {
        a.outputs.clone()
    };
    let mut rig_out = Vec::new();
    let mut endo_out = Vec::new();
    for n in &outputs {
        if let Some(r) = n.strip_prefix("Rig.") {
            rig_out.push(r.to_string());
        } else if let Some(e) = n.strip_prefix("Endoscope.") {
            endo_out.push(e.to_string());
        } else {
            bail!(
                "--rig output \"{n}\": name a variable of an element of VesRigSystem, \
                 Rig.<VesRig output> or Endoscope.<VesEndoscope output>"
            );
        }
    }
    // The endoscope's operating point, force-driven as the system drives it: the thrust that
    // keeps its speed is the resistance plus the hand admittance's share (drive.rs).
    let (runner, speed) = run_to(sc, a.at)?;
    let mut state = runner.sim.state().clone();
    let o = runner.sim.outputs();
    let (thrust, twist) = match sc.drive.mode {
        DriveMode::Force => (state.drive.thrust_force, state.drive.twist_torque),
        DriveMode::Motion => (
            o.handle_force + sc.drive.hand_damping * speed,
            o.handle_torque,
        ),
    };
    let depth = runner.sim.insertion_depth();
    let mut force_sc = sc.clone();
    force_sc.drive.mode = DriveMode::Force;
    // The scripted expert prescribes motion; the force-driven endoscope holds the expert's
    // last inputs (angulation) instead.
    force_sc.drive.expert = None;
    state.drive.thrust_force = thrust;
    state.drive.twist_torque = twist;
    let mut sim = ves_physics::Simulation::new(&force_sc)?;
    sim.set_state(state)?;
    let u_endo = sim.state().drive;
    let endo = linearize(&mut sim, dt, &u_endo, &[2, 3], &endo_out)?;
    let op = RigOperatingPoint {
        velocity_m_s: speed,
        hand_force_n: thrust,
        hand_torque_nm: twist,
        depth_m: depth,
    };
    let rig = linearize_rig(&cfg, &op, dt, &rig_out)?;
    let endo_file = LinearFile::endoscope(String::new(), Vec::new(), endo);
    let time = endo_file.time;
    Ok(compose(scenario, time, &inputs, &outputs, &rig, &endo_file))
}

/// The block-diagonal plant [Rig; Endoscope] with the chosen inputs and outputs.
fn compose(
    scenario: String,
    time: f64,
    inputs: &[String],
    outputs: &[String],
    rig: &RigLinearModel,
    endo: &LinearFile,
) -> LinearFile {
    let (nr, ne) = (rig.x0.len(), endo.x0.len());
    let n = nr + ne;
    // Column of each chosen input: (block, index within the block's inputs).
    let in_col: Vec<(bool, usize)> = inputs
        .iter()
        .map(|name| {
            let k = RIG_SYSTEM_INPUTS
                .iter()
                .position(|x| x == name)
                .expect("inputs checked");
            if k < 4 {
                (true, k)
            } else {
                (false, k - 4)
            }
        })
        .collect();
    let mut a = vec![vec![0.0; n]; n];
    let mut b = vec![vec![0.0; inputs.len()]; n];
    for (row, src) in a.iter_mut().zip(&rig.a) {
        row[..nr].copy_from_slice(src);
    }
    for (row, src) in a[nr..].iter_mut().zip(&endo.a) {
        row[nr..].copy_from_slice(src);
    }
    let mut u0 = Vec::new();
    let mut input_units = Vec::new();
    for (j, &(is_rig, k)) in in_col.iter().enumerate() {
        if is_rig {
            for (row, src) in b.iter_mut().zip(&rig.b) {
                row[j] = src[k];
            }
            u0.push(rig.u0[k]);
            input_units.push(rig.input_units[k].clone());
        } else {
            for (row, src) in b[nr..].iter_mut().zip(&endo.b) {
                row[j] = src[k];
            }
            u0.push(endo.u0[k]);
            input_units.push(unit_of(&RIG_SYSTEM_INPUTS[4 + k]["Endoscope.".len()..]));
        }
    }
    let (mut c, mut d, mut y0, mut output_units) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut kr, mut ke) = (0, 0);
    for name in outputs {
        let mut crow = vec![0.0; n];
        let drow: Vec<f64>;
        if name.starts_with("Rig.") {
            crow[..nr].copy_from_slice(&rig.c[kr]);
            drow = in_col
                .iter()
                .map(|&(is_rig, k)| if is_rig { rig.d[kr][k] } else { 0.0 })
                .collect();
            y0.push(rig.y0[kr]);
            output_units.push(rig.output_units[kr].clone());
            kr += 1;
        } else {
            crow[nr..].copy_from_slice(&endo.c[ke]);
            drow = in_col
                .iter()
                .map(|&(is_rig, k)| if is_rig { 0.0 } else { endo.d[ke][k] })
                .collect();
            y0.push(endo.y0[ke]);
            output_units.push(endo.output_units[ke].clone());
            ke += 1;
        }
        c.push(crow);
        d.push(drow);
    }
    let mut x0 = rig.x0.clone();
    x0.extend_from_slice(&endo.x0);
    LinearFile {
        scenario,
        dt: rig.dt,
        time,
        inputs: inputs.to_vec(),
        input_units,
        u0,
        outputs: outputs.to_vec(),
        output_units,
        y0,
        x0,
        a,
        b,
        c,
        d,
        blocks: vec![("Rig".into(), nr), ("Endoscope".into(), ne)],
        notes: rig.notes.clone(),
    }
}

/// Unit of an FMU variable from the endoscope FMU's table ("" when it has none).
fn unit_of(name: &str) -> String {
    let t = ves_endoscope_fmu::vars::table();
    t.row_by_name(name)
        .and_then(|r| match &t.specs()[r].ty {
            VarType::Real { unit, .. } => unit.clone(),
            _ => None,
        })
        .unwrap_or_default()
}

/// What a model file holds: a discrete-time linear model with named, unit-carrying inputs
/// and outputs (row-major matrices).
pub struct LinearFile {
    pub scenario: String,
    /// Sampling period [s] and time of the operating point [s].
    pub dt: f64,
    pub time: f64,
    pub inputs: Vec<String>,
    pub input_units: Vec<String>,
    pub u0: Vec<f64>,
    pub outputs: Vec<String>,
    pub output_units: Vec<String>,
    pub y0: Vec<f64>,
    pub x0: Vec<f64>,
    pub a: Vec<Vec<f64>>,
    pub b: Vec<Vec<f64>>,
    pub c: Vec<Vec<f64>>,
    pub d: Vec<Vec<f64>>,
    /// The state vector's blocks (element, state count) when the model is composed (--rig).
    pub blocks: Vec<(String, usize)>,
    /// What the user should know about the operating point.
    pub notes: Vec<String>,
}

impl LinearFile {
    /// The endoscope's model, its signals named as the VesEndoscope FMU's variables.
    pub fn endoscope(scenario: String, inputs: Vec<String>, m: LinearModel) -> Self {
        Self {
            scenario,
            dt: m.dt,
            time: m.time,
            input_units: inputs.iter().map(|n| unit_of(n)).collect(),
            inputs,
            u0: m.u0,
            output_units: m.outputs.iter().map(|n| unit_of(n)).collect(),
            outputs: m.outputs,
            y0: m.y0,
            x0: m.x0,
            a: m.a,
            b: m.b,
            c: m.c,
            d: m.d,
            blocks: Vec::new(),
            notes: Vec::new(),
        }
    }

    fn n_states(&self) -> usize {
        self.x0.len()
    }
}

fn matrix(rows: &[Vec<f64>], cols: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), cols, |i, j| rows[i][j])
}

/// Steady-state gain D + C (I − A)⁻¹ B of the deviation model (None if I − A is singular).
fn dc_gain(m: &LinearFile) -> Option<DMatrix<f64>> {
    let n = m.n_states();
    let a = matrix(&m.a, n);
    let b = matrix(&m.b, m.inputs.len());
    let c = matrix(&m.c, n);
    let d = matrix(&m.d, m.inputs.len());
    let lu = (DMatrix::identity(n, n) - a).lu();
    lu.solve(&b).map(|x| d + c * x)
}

/// The eigenvalues of A (block by block when the model is composed), by a bounded QR
/// iteration: on large models (the adult case's 490 states) nalgebra's unbounded Schur
/// iteration does not converge (it ran for more than 10 minutes). None if it did not converge.
fn eigenvalues(f: &LinearFile) -> Option<Vec<nalgebra::Complex<f64>>> {
    let n = f.n_states();
    let schur = |start: usize, k: usize| {
        DMatrix::from_fn(k, k, |i, j| f.a[start + i][start + j])
            .try_schur(f64::EPSILON, 100 * k.max(1))
            .map(|s| s.complex_eigenvalues().iter().copied().collect::<Vec<_>>())
    };
    schur(0, n).or_else(|| {
        let mut all = Vec::with_capacity(n);
        let mut start = 0;
        for (_, k) in &f.blocks {
            all.extend(schur(start, *k)?);
            start += k;
        }
        (!f.blocks.is_empty()).then_some(all)
    })
}

fn print_summary(f: &LinearFile, out: &Path) {
    let m = f;
    let n = m.n_states();
    let eig = eigenvalues(f);
    let radius = eig.as_ref().map_or_else(
        || "not computed (the QR iteration did not converge)".to_string(),
        |e| format!("{:.6}", e.iter().map(|z| z.norm()).fold(0.0, f64::max)),
    );
    println!(
        "operating point  t = {:.4} s of {} (inputs of its last step held)",
        m.time, f.scenario
    );
    println!(
        "model            discrete, dt = {} s: {n} states, {} inputs, {} outputs; spectral radius of A {radius}",
        m.dt,
        m.inputs.len(),
        m.outputs.len()
    );
    if !f.blocks.is_empty() {
        let b: Vec<String> = f.blocks.iter().map(|(e, k)| format!("{e} {k}")).collect();
        println!("state blocks     {} (block-diagonal A)", b.join(", "));
    }
    for note in &f.notes {
        println!("note             {note}");
    }
    for (k, name) in f.inputs.iter().enumerate() {
        println!(
            "  input  {name:24} u0 = {:>12.6e} {}",
            m.u0[k], f.input_units[k]
        );
    }
    for (k, name) in m.outputs.iter().enumerate() {
        println!(
            "  output {name:24} y0 = {:>12.6e} {}",
            m.y0[k], f.output_units[k]
        );
    }
    let integrators = eig
        .as_ref()
        .map(|e| e.iter().filter(|z| (**z - 1.0).norm() < 1e-6).count());
    if integrators.is_none() {
        println!("steady-state gain: not computed (no eigenvalues to tell integrators)");
    } else if let Some(integrators @ 1..) = integrators {
        println!(
            "steady-state gain: none, A has {integrators} eigenvalue(s) at 1 (integrators: a \
             position that a held input deviation keeps moving)"
        );
    } else if let Some(g) = dc_gain(m) {
        println!("steady-state gain (held input deviation -> output deviation):");
        for (i, o) in m.outputs.iter().enumerate() {
            let row: Vec<String> = (0..f.inputs.len())
                .map(|j| format!("{:>12.5e}", g[(i, j)]))
                .collect();
            println!("  {o:24} {}", row.join(" "));
        }
    }
    println!("written          {}", out.display());
}

fn write_json(f: &LinearFile, out: &Path) -> Result<()> {
    let m = f;
    let sig = |names: &[String], units: &[String], values: &[f64]| -> serde_json::Value {
        names
            .iter()
            .zip(units)
            .zip(values)
            .map(|((n, u), v)| serde_json::json!({"name": n, "unit": u, "value": v}))
            .collect()
    };
    let v = serde_json::json!({
        "kind": "discrete",
        "dt": m.dt,
        "scenario": f.scenario,
        "time": m.time,
        "inputs": sig(&f.inputs, &f.input_units, &m.u0),
        "outputs": sig(&m.outputs, &f.output_units, &m.y0),
        "n_states": m.n_states(),
        "x0": m.x0,
        "A": m.a, "B": m.b, "C": m.c, "D": m.d,
    });
    let mut v = v;
    if !f.blocks.is_empty() {
        v["blocks"] = f
            .blocks
            .iter()
            .map(|(e, k)| serde_json::json!({"element": e, "states": k}))
            .collect();
        v["notes"] = serde_json::json!(f.notes);
    }
    std::fs::write(out, serde_json::to_string_pretty(&v)? + "\n")
        .with_context(|| format!("writing {}", out.display()))
}

/// `(name, rows, cols, row-major values)` of every numeric array of the file.
fn arrays(f: &LinearFile) -> Vec<(&'static str, usize, usize, Vec<f64>)> {
    let m = f;
    let (n, k, p) = (m.n_states(), m.inputs.len(), m.outputs.len());
    let flat = |rows: &[Vec<f64>]| rows.iter().flatten().copied().collect::<Vec<f64>>();
    vec![
        ("A", n, n, flat(&m.a)),
        ("B", n, k, flat(&m.b)),
        ("C", p, n, flat(&m.c)),
        ("D", p, k, flat(&m.d)),
        ("u0", k, 1, m.u0.clone()),
        ("y0", p, 1, m.y0.clone()),
        ("x0", n, 1, m.x0.clone()),
        ("dt", 1, 1, vec![m.dt]),
        ("time", 1, 1, vec![m.time]),
    ]
    .into_iter()
    .chain((!f.blocks.is_empty()).then(|| {
        let k: Vec<f64> = f.blocks.iter().map(|(_, k)| *k as f64).collect();
        ("block_states", k.len(), 1, k)
    }))
    .collect()
}

fn string_arrays(f: &LinearFile) -> Vec<(&'static str, Vec<String>)> {
    let mut v = vec![
        ("inputs", f.inputs.clone()),
        ("outputs", f.outputs.clone()),
        ("input_units", f.input_units.clone()),
        ("output_units", f.output_units.clone()),
    ];
    if !f.blocks.is_empty() {
        v.push(("blocks", f.blocks.iter().map(|(e, _)| e.clone()).collect()));
    }
    v
}

/// One `.npy` (format 1.0): magic, header dict padded to a multiple of 64 bytes, data.
fn npy(descr: &str, shape: &str, data: &[u8]) -> Vec<u8> {
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    header.push('\n');
    let mut b = b"\x93NUMPY\x01\x00".to_vec();
    b.extend_from_slice(
        &u16::try_from(header.len())
            .unwrap_or(u16::MAX)
            .to_le_bytes(),
    );
    b.extend_from_slice(header.as_bytes());
    b.extend_from_slice(data);
    b
}

fn write_npz(f: &LinearFile, out: &Path) -> Result<()> {
    let mut entries: Vec<ves_fmi_export::package::Entry> = Vec::new();
    for (name, r, c, v) in arrays(f) {
        let shape = match name {
            "dt" | "time" => "()".to_string(),
            "u0" | "y0" | "x0" | "block_states" => format!("({r},)"),
            _ => format!("({r}, {c})"),
        };
        let data: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        entries.push((format!("{name}.npy"), npy("<f8", &shape, &data), 0o644));
    }
    for (name, list) in string_arrays(f) {
        let width = list
            .iter()
            .map(|s| s.chars().count())
            .max()
            .unwrap_or(1)
            .max(1);
        let mut data = Vec::new();
        for s in &list {
            let mut chars: Vec<u32> = s.chars().map(u32::from).collect();
            chars.resize(width, 0);
            data.extend(chars.iter().flat_map(|c| c.to_le_bytes()));
        }
        let shape = format!("({},)", list.len());
        entries.push((
            format!("{name}.npy"),
            npy(&format!("<U{width}"), &shape, &data),
            0o644,
        ));
    }
    ves_fmi_export::package::write_zip(&entries, out)
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", out.display()))
}

/// A MAT-file data element: type, byte count, data padded to 8 bytes.
fn mat_element(ty: u32, data: &[u8]) -> Vec<u8> {
    let mut b = Vec::with_capacity(8 + data.len() + 7);
    b.extend_from_slice(&ty.to_le_bytes());
    b.extend_from_slice(&u32::try_from(data.len()).unwrap_or(u32::MAX).to_le_bytes());
    b.extend_from_slice(data);
    b.resize(b.len().div_ceil(8) * 8, 0);
    b
}

const MI_INT8: u32 = 1;
const MI_UINT16: u32 = 4;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_DOUBLE: u32 = 9;
const MI_MATRIX: u32 = 14;
const MX_CHAR: u32 = 4;
const MX_DOUBLE: u32 = 6;

/// A miMATRIX of class `class`, `rows`×`cols`, with the real part `part` (column-major).
fn mat_matrix(name: &str, class: u32, rows: usize, cols: usize, part: Vec<u8>) -> Vec<u8> {
    let mut body = Vec::new();
    let flags: Vec<u8> = [class, 0]
        .iter()
        .flat_map(|x: &u32| x.to_le_bytes())
        .collect();
    body.extend(mat_element(MI_UINT32, &flags));
    let dims: Vec<u8> = [rows, cols]
        .iter()
        .flat_map(|&d| i32::try_from(d).unwrap_or(i32::MAX).to_le_bytes())
        .collect();
    body.extend(mat_element(MI_INT32, &dims));
    body.extend(mat_element(MI_INT8, name.as_bytes()));
    body.extend(part);
    mat_element(MI_MATRIX, &body)
}

fn write_mat(f: &LinearFile, out: &Path) -> Result<()> {
    let mut b = Vec::new();
    let mut text = format!(
        "MATLAB 5.0 MAT-file, written by ves linearize ({}), linear model at t = {} s",
        f.scenario, f.time
    )
    .into_bytes();
    text.resize(116, b' ');
    b.extend_from_slice(&text);
    b.extend_from_slice(&[0u8; 8]); // no subsystem data
    b.extend_from_slice(&0x0100u16.to_le_bytes());
    b.extend_from_slice(b"IM");
    for (name, r, c, v) in arrays(f) {
        // Column-major.
        let data: Vec<u8> = (0..c)
            .flat_map(|j| (0..r).map(move |i| (i, j)))
            .flat_map(|(i, j)| v[i * c + j].to_le_bytes())
            .collect();
        b.extend(mat_matrix(
            name,
            MX_DOUBLE,
            r,
            c,
            mat_element(MI_DOUBLE, &data),
        ));
    }
    for (name, list) in string_arrays(f) {
        // A char matrix: one name per row, padded with spaces (column-major UTF-16).
        let width = list
            .iter()
            .map(|s| s.encode_utf16().count())
            .max()
            .unwrap_or(1)
            .max(1);
        let rows: Vec<Vec<u16>> = list
            .iter()
            .map(|s| {
                let mut u: Vec<u16> = s.encode_utf16().collect();
                u.resize(width, u16::from(b' '));
                u
            })
            .collect();
        let data: Vec<u8> = (0..width)
            .flat_map(|j| rows.iter().map(move |r| r[j]))
            .flat_map(u16::to_le_bytes)
            .collect();
        b.extend(mat_matrix(
            name,
            MX_CHAR,
            list.len(),
            width,
            mat_element(MI_UINT16, &data),
        ));
    }
    std::fs::write(out, b).with_context(|| format!("writing {}", out.display()))
}
