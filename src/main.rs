//! `ves` — command-line front end of the virtual endoscope simulator.
//!
//! A thin binary over the library crates: `ves run` drives the physics core
//! (`ves-physics`) through a scenario and writes CSV.

mod csv_out;
mod fmu_cmd;
mod run_cmd;
mod validate_cmd;

use std::path::PathBuf;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "ves", version, about = "Virtual endoscope simulator")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario (default: the embedded VES Fig. 12 scenario) and write results as CSV.
    Run {
        /// Scenario TOML file; omitted = embedded default.
        scenario: Option<PathBuf>,
        /// Output CSV file.
        #[arg(long, default_value = "results.csv")]
        out: PathBuf,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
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
    /// Scenario utilities.
    Scenario {
        #[command(subcommand)]
        action: ScenarioAction,
    },
}

#[derive(Subcommand)]
enum ScenarioAction {
    /// Print the embedded default scenario (documented TOML).
    Default,
    /// Parse and validate a scenario file.
    Check { file: PathBuf },
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let r = match cli.command {
        Command::Run {
            scenario,
            out,
            quiet,
        } => run_cmd::run(scenario.as_deref(), &out, quiet),
        Command::Validate { case, out } => validate_cmd::run(case.as_deref(), &out),
        Command::Fmu { action } => fmu_cmd::run(action),
        Command::Scenario { action } => match action {
            ScenarioAction::Default => {
                print!("{}", ves_physics::scenario::DEFAULT_SCENARIO_TOML);
                Ok(())
            }
            ScenarioAction::Check { file } => run_cmd::load_scenario(Some(&file)).map(|s| {
                println!("{}: ok ({})", file.display(), s.name);
            }),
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
