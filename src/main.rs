//! `ves` — command-line front end of the virtual endoscope simulator.
//!
//! A thin binary over the library crates: `ves run` drives the physics core
//! (`ves-physics`) through a scenario, writes CSV and a plot (drawn with the validation
//! report's plotting code, `ves-validation`), summarizes what happened physically, and
//! streams the run to the monitor with `--live`; `ves view` serves the monitor (`ves-viewer`);
//! `ves sweep` runs a grid or Latin hypercube of scenarios on all cores into one CSV.

mod anatomy_cmd;
mod bridge_cmd;
mod calibrate_cmd;
mod csv_out;
mod fmu_cmd;
mod linearize_cmd;
mod rig_cmd;
mod run_cmd;
mod run_plot;
mod run_stats;
mod sweep;
mod sweep_cmd;
mod validate_cmd;
mod view_cmd;

use std::path::PathBuf;

use anyhow::Context;
use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "ves", version, about = "Virtual endoscope simulator")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario (default: the main job, the embedded adult colonoscopy with the scripted
    /// expert), write results as CSV and a plot beside it (results.csv → results.png), and
    /// summarize what happened, with the trainee metrics.
    Run {
        /// Scenario TOML file; omitted = the embedded case of --case.
        scenario: Option<PathBuf>,
        /// Embedded case (`ves scenario list`): adult (default), adult_novice, fig12.
        #[arg(long, conflicts_with = "scenario")]
        case: Option<String>,
        /// Output CSV file (the plot goes beside it, with the extension .png).
        #[arg(long, default_value = "results.csv")]
        out: PathBuf,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Do not write the plot.
        #[arg(long)]
        no_plot: bool,
        /// Stream the run to a monitor (`ves view --live`) at ADDR (default 127.0.0.1:8765),
        /// at up to 60 frames per second, paced to real time unless --pace says otherwise.
        #[arg(long, value_name = "ADDR", num_args = 0..=1,
              default_missing_value = ves_live::DEFAULT_ADDRESS)]
        live: Option<String>,
        /// Run at this multiple of real time (0 = as fast as possible); default 1 with --live,
        /// 0 without.
        #[arg(long, value_name = "FACTOR")]
        pace: Option<f64>,
    },
    /// Parameter sweep: run a grid or Latin hypercube over scenario fields (SPEC, a TOML file;
    /// see README "Parameter sweeps") on all cores, one CSV row per sample with its inputs and
    /// outputs, appended as samples finish and sorted at the end; resumable.
    Sweep(sweep_cmd::Args),
    /// The monitor: serve a local web page with the 3D outside view, the endoscopic view and
    /// gauges, replaying a run CSV (`ves run --out`) or showing live streams.
    View {
        /// Run CSV to replay (the colon comes from RUN.scenario.toml beside it).
        run: Option<PathBuf>,
        /// Live mode: listen at ADDR (default 127.0.0.1:8765) for simulations streaming to
        /// ws://ADDR/ingest (`ves run --live`, `ves bridge --live`, the FMU's live_address).
        #[arg(long, value_name = "ADDR", num_args = 0..=1,
              default_missing_value = ves_live::DEFAULT_ADDRESS, conflicts_with = "run")]
        live: Option<String>,
        /// Replay: listen address of the page (port 0 = any free port).
        #[arg(long, default_value = ves_live::DEFAULT_ADDRESS, conflicts_with = "live")]
        addr: String,
        /// Replay: scenario for the colon geometry (default: RUN.scenario.toml beside the run).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Allow a non-loopback listen address (the monitor has no authentication).
        #[arg(long)]
        allow_remote: bool,
    },
    /// Run the validation suite and write `report.md` with plots (non-zero exit on failure).
    Validate {
        /// Run only this case (exact name, or cases whose name contains it).
        #[arg(long)]
        case: Option<String>,
        /// Output directory.
        #[arg(long, default_value = "target/validation")]
        out: PathBuf,
    },
    /// FMU packaging (`ves fmu build`).
    Fmu {
        #[command(subcommand)]
        action: fmu_cmd::FmuAction,
    },
    /// Virtual VES-II rig: the mechanism model with a scripted hand, served in real time on UDP.
    RigSim {
        /// Listen address, `udp://HOST:PORT`.
        #[arg(long, default_value = "udp://127.0.0.1:5005")]
        listen: String,
        /// Rig configuration TOML (default: documented defaults, see device-bridge/rig.toml).
        #[arg(long)]
        rig: Option<PathBuf>,
        /// Hand script TOML (default: hand at rest).
        #[arg(long)]
        hand: Option<PathBuf>,
        /// Stop after this many seconds (default: run until Ctrl-C).
        #[arg(long)]
        duration: Option<f64>,
    },
    /// Bridge a rig (hardware or `ves rig-sim`) to the endoscope FMU in a 1 kHz real-time loop,
    /// or (`--virtual-lockstep`) run it against an in-process virtual rig without a wall clock.
    Bridge {
        /// Rig address: `udp://HOST:PORT` or `serial:///dev/PATH[?baud=N]`.
        #[arg(long, required_unless_present = "virtual_lockstep")]
        rig: Option<String>,
        /// Deterministic lockstep against an in-process virtual rig at the servo rate, with
        /// fmpy's Jacobi timing (the run VesRigSystem.ssp is compared with); default 6 s.
        #[arg(long, conflicts_with = "rig")]
        virtual_lockstep: bool,
        /// `--virtual-lockstep`: hand script TOML (default: the embedded device-bridge/hand.toml).
        #[arg(long, requires = "virtual_lockstep")]
        hand: Option<PathBuf>,
        /// The endoscope FMU (`ves fmu build` writes target/fmu/VesEndoscope.fmu).
        #[arg(long, default_value = "target/fmu/VesEndoscope.fmu")]
        fmu: PathBuf,
        /// Servo mode.
        #[arg(long, value_enum, default_value = "impedance")]
        mode: bridge_cmd::Mode,
        /// Rig configuration TOML (must match the rig's).
        #[arg(long = "rig-config")]
        rig_config: Option<PathBuf>,
        /// FMU `scenario` parameter (a file in the FMU's resources/, e.g. motion_insertion.toml).
        #[arg(long)]
        scenario: Option<String>,
        /// Log every cycle to this CSV file (flushed every 0.1 s).
        #[arg(long)]
        record: Option<PathBuf>,
        /// Stop after this many seconds (default: run until Ctrl-C).
        #[arg(long)]
        duration: Option<f64>,
        /// Elastic mode: virtual spring stiffness [N/m].
        #[arg(long, default_value_t = 200.0)]
        stiffness: f64,
        /// Elastic mode: contact depth [m].
        #[arg(long, default_value_t = 0.02)]
        contact_depth: f64,
        /// Do not ask for SCHED_FIFO / mlockall.
        #[arg(long)]
        no_rt: bool,
        /// Stream the endoscope to a monitor (`ves view --live`) at ADDR (default
        /// 127.0.0.1:8765), through the FMU's `live_address` parameter.
        #[arg(long, value_name = "ADDR", num_args = 0..=1,
              default_missing_value = ves_live::DEFAULT_ADDRESS)]
        live: Option<String>,
    },
    /// Calibrate the deformable colon: simulate the poke test, fit EI, EA and the wall
    /// stiffness to SPEC's target curve (grid search, then Levenberg–Marquardt), write the
    /// fitted values as a scenario fragment and a plot beside it (OUT.toml → OUT.png).
    Calibrate {
        /// Calibration spec TOML (e.g. validation/calibration/colon.toml).
        spec: PathBuf,
        /// Points per fitted parameter, overriding the spec's (a quick run: --grid 3).
        #[arg(long)]
        grid: Option<usize>,
        /// Levenberg–Marquardt iterations at most, overriding the spec's `refine.max_iterations`.
        #[arg(long)]
        iterations: Option<usize>,
        /// Scenario fragment to write (the plot goes beside it, with the extension .png).
        #[arg(long, default_value = "calibration.toml")]
        out: PathBuf,
        /// No progress lines.
        #[arg(long)]
        quiet: bool,
    },
    /// Write the closed-form poke target built from literature values (the shipped
    /// validation/calibration/colon_wall_target.csv).
    CalibrateTarget {
        /// Output CSV.
        out: PathBuf,
    },
    /// Patient anatomy: import a centreline with lumen radius (CSV, JSON, VMTK/3D Slicer
    /// .vtp) as a scenario `[colon]` fragment, or export a scenario's colon.
    Anatomy {
        #[command(subcommand)]
        action: anatomy_cmd::AnatomyAction,
    },
    /// Linear model of the endoscope at an operating point of a scenario run: discrete-time
    /// A, B, C, D at the scenario's step, inputs and outputs named as the VesEndoscope FMU's
    /// variables, written as .json, .npz or .mat.
    Linearize(linearize_cmd::LinearizeArgs),
    /// Scenario utilities.
    Scenario {
        #[command(subcommand)]
        action: ScenarioAction,
    },
}

#[derive(Subcommand)]
enum ScenarioAction {
    /// Print the main job's scenario, the embedded adult colonoscopy (documented TOML).
    Default,
    /// List the embedded cases.
    List,
    /// Print an embedded case's scenario (TOML).
    Show { case: String },
    /// Parse and validate a scenario file.
    Check { file: PathBuf },
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let r = match cli.command {
        Command::Run {
            scenario,
            case,
            out,
            quiet,
            no_plot,
            live,
            pace,
        } => run_cmd::run(
            scenario.as_deref(),
            case.as_deref(),
            &out,
            quiet,
            !no_plot,
            live.as_deref(),
            pace,
        ),
        Command::Sweep(args) => sweep_cmd::run(args),
        Command::View {
            run,
            live,
            addr,
            scenario,
            allow_remote,
        } => view_cmd::run(view_cmd::Args {
            run,
            live,
            addr,
            scenario,
            allow_remote,
        }),
        Command::Validate { case, out } => validate_cmd::run(case.as_deref(), &out),
        Command::Fmu { action } => fmu_cmd::run(action),
        Command::RigSim {
            listen,
            rig,
            hand,
            duration,
        } => rig_cmd::run(&listen, rig.as_deref(), hand.as_deref(), duration),
        Command::Bridge {
            rig,
            virtual_lockstep,
            hand,
            fmu,
            mode,
            rig_config,
            scenario,
            record,
            duration,
            stiffness,
            contact_depth,
            no_rt,
            live,
        } => bridge_cmd::run(bridge_cmd::Args {
            rig,
            virtual_lockstep,
            hand,
            fmu,
            mode,
            rig_config,
            scenario,
            record,
            duration,
            stiffness,
            contact_depth,
            no_rt,
            live,
        }),
        Command::Calibrate {
            spec,
            grid,
            iterations,
            out,
            quiet,
        } => calibrate_cmd::run(&spec, grid, iterations, &out, quiet),
        Command::CalibrateTarget { out } => calibrate_cmd::target(&out),
        Command::Anatomy { action } => anatomy_cmd::run(action),
        Command::Linearize(a) => linearize_cmd::run(&a),
        Command::Scenario { action } => match action {
            ScenarioAction::Default => {
                print!("{}", ves_physics::scenario::ADULT_SCENARIO_TOML);
                Ok(())
            }
            ScenarioAction::List => {
                for (name, what) in ves_physics::scenario::CASES {
                    println!("{name:14} {what}");
                }
                Ok(())
            }
            ScenarioAction::Show { case } => ves_physics::Scenario::case_toml(&case)
                .map(|t| print!("{t}"))
                .map_err(anyhow::Error::from),
            ScenarioAction::Check { file } => {
                run_cmd::load_scenario(Some(&file), None).and_then(|s| {
                    // What `ves run` would also refuse: an insertion beyond the scope.
                    s.check_insertion_range()
                        .with_context(|| format!("in scenario {}", file.display()))?;
                    println!("{}: ok ({})", file.display(), s.name);
                    Ok(())
                })
            }
        },
    };
    match r {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
