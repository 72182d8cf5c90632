//! `ves fmu build`: build the FMU binaries with cargo and package `VesEndoscope.fmu`,
//! `VesRig.fmu` and `VesController.fmu` (see `ves_endoscope_fmu::package`,
//! `ves_rig_fmu::package`, `ves_controller_fmu::package`; all write through
//! `ves_fmi_export::package`); with all three, also the `VesRigSystem.ssp` wiring them
//! (`ves_device_bridge::ssp`), and with `--controller my.fmu` the variant
//! `VesRigSystem_<modelIdentifier>.ssp` with the user's controller FMU in the controller slot.
//! `ves fmu slot` prints the slot (`ves_device_bridge::ssp::CONTROLLER_SLOT`).

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Subcommand, ValueEnum};
use ves_fmi_export::package::{self as pkg, FmuPackage};

/// Which FMU(s) `ves fmu build` builds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Model {
    /// `VesEndoscope.fmu` (the physics, CS + ME).
    Endoscope,
    /// `VesRig.fmu` (the roller rig mechanism as a plant, CS).
    Rig,
    /// `VesController.fmu` (the rig's host controller / servo, CS).
    Controller,
    /// All three.
    All,
}

#[derive(Subcommand)]
pub enum FmuAction {
    /// Build the FMU binaries (`cargo build -p <crate> --release`, `$CARGO` if set) and write
    /// `<target dir>/fmu/{VesEndoscope,VesRig,VesController}.fmu` (and, with all three,
    /// `VesRigSystem.ssp`).
    Build {
        /// Which FMU to build (default: all; with `--out` or `--library` and no `--model`:
        /// endoscope, as before the rig FMUs existed).
        #[arg(long, value_enum)]
        model: Option<Model>,
        /// Build the binaries with the dev profile instead of release.
        #[arg(long)]
        debug: bool,
        /// Output file (only with a single `--model`; default: `<target dir>/fmu/<id>.fmu`,
        /// the target dir being `$CARGO_TARGET_DIR` or `<workspace>/target`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Package this already built shared library instead of running cargo (only with a
        /// single `--model`; for rig/controller it must have been built with
        /// `--features export`).
        #[arg(long)]
        library: Option<PathBuf>,
        /// Build a scenario-exact VesEndoscope: this scenario TOML baked in, exactly its
        /// nodes as model-exchange states and per-node outputs (no padding), its start values
        /// and default experiment, no `scenario` parameter. Default output:
        /// `<target dir>/fmu/VesEndoscope-<file stem>.fmu`.
        #[arg(long, value_name = "FILE")]
        scenario: Option<PathBuf>,
        /// Also write the system with this co-simulation controller FMU in the controller
        /// slot instead of VesController (checked against the slot's variables, see `ves fmu
        /// slot`): `<target dir>/fmu/VesRigSystem_<modelIdentifier>.ssp`, or `--out`. Builds
        /// all three FMUs (only with `--model all` or no `--model`).
        #[arg(long, value_name = "FMU")]
        controller: Option<PathBuf>,
        /// FMI version of the model description: 2 (default) or 3. `--fmi 3` writes the
        /// FMI 3.0 VesEndoscope (Co-Simulation and Model Exchange, arrays as array
        /// variables; the same binary, which exports both APIs):
        /// `<target dir>/fmu/VesEndoscope-fmi3.fmu` (with `--scenario`:
        /// `VesEndoscope-<file stem>-fmi3.fmu`). Endoscope only.
        #[arg(long, value_name = "VERSION", default_value_t = 2,
              value_parser = clap::value_parser!(u8).range(2..=3))]
        fmi: u8,
    },
    /// Print the controller slot of VesRigSystem.ssp: the variables a controller FMU must
    /// accept and provide, what they are connected to and what they mean (Markdown table).
    Slot,
}

fn packages(model: Model) -> Vec<&'static FmuPackage> {
    let endoscope = &ves_endoscope_fmu::package::PACKAGE;
    let rig = &ves_rig_fmu::package::PACKAGE;
    let controller = &ves_controller_fmu::package::PACKAGE;
    match model {
        Model::Endoscope => vec![endoscope],
        Model::Rig => vec![rig],
        Model::Controller => vec![controller],
        Model::All => vec![endoscope, rig, controller],
    }
}

/// The VesEndoscope shared library: `library` as given, or built with cargo.
fn endoscope_library(
    library: Option<PathBuf>,
    debug: bool,
    target: &std::path::Path,
) -> Result<PathBuf> {
    match library {
        Some(l) => Ok(l),
        None => ves_endoscope_fmu::package::PACKAGE
            .cargo_build(if debug { "debug" } else { "release" }, target, false)
            .context("building the VesEndoscope binary"),
    }
}

pub fn run(action: FmuAction) -> Result<()> {
    match action {
        FmuAction::Slot => {
            print!("{}", ves_device_bridge::ssp::slot_table_markdown());
            Ok(())
        }
        FmuAction::Build {
            scenario: Some(_),
            controller: Some(_),
            ..
        } => bail!("--scenario and --controller cannot be combined"),
        FmuAction::Build {
            model,
            debug,
            out,
            library,
            scenario: Some(scenario),
            controller: None,
            fmi,
        } => {
            if model.is_some_and(|m| m != Model::Endoscope) {
                bail!("--scenario builds the endoscope FMU (--model endoscope)");
            }
            let mut text = std::fs::read_to_string(&scenario)
                .with_context(|| format!("reading {}", scenario.display()))?;
            // A scenario naming files (a patient centreline) is baked resolved, so the FMU
            // carries their content.
            if ves_physics::Scenario::from_toml_str(&text)
                .is_ok_and(|s| s.unresolved_file().is_some())
            {
                text = crate::run_cmd::load_scenario(Some(&scenario), None)?.to_toml_string();
            }
            let target = pkg::target_dir();
            let k = &ves_endoscope_fmu::package::PACKAGE;
            let lib = endoscope_library(library, debug, &target)?;
            let stem = scenario
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scenario".into());
            let suffix = if fmi == 3 { "-fmi3" } else { "" };
            let out = out.unwrap_or_else(|| {
                target
                    .join("fmu")
                    .join(format!("{}-{stem}{suffix}.fmu", k.model_identifier))
            });
            let (r, guid) =
                ves_endoscope_fmu::package::build_scenario_fmu_version(&lib, &text, &out, fmi == 3)
                    .with_context(|| {
                        format!("packaging {} for {}", out.display(), scenario.display())
                    })?;
            println!(
                "{} (scenario-exact: {}, FMI {fmi}.0)",
                k.model_identifier,
                scenario.display()
            );
            println!("  binary      {}", lib.display());
            println!("  guid        {guid}");
            println!("  entries     {}", r.entries.join(", "));
            println!("  fmu         {} ({} bytes)", out.display(), r.bytes);
            Ok(())
        }
        FmuAction::Build {
            model,
            debug,
            out,
            library,
            scenario: None,
            controller,
            fmi,
        } => {
            if fmi == 3 {
                if controller.is_some() || model.is_some_and(|m| m != Model::Endoscope) {
                    bail!("--fmi 3 builds the endoscope FMU only (VesRig, VesController and the SSP are FMI 2.0)");
                }
                let target = pkg::target_dir();
                let k = &ves_endoscope_fmu::package::PACKAGE;
                let lib = endoscope_library(library, debug, &target)?;
                let out = out.unwrap_or_else(|| {
                    target
                        .join("fmu")
                        .join(format!("{}-fmi3.fmu", k.model_identifier))
                });
                let r = ves_endoscope_fmu::package::archive_fmi3(&lib)
                    .and_then(|a| a.write(&out))
                    .with_context(|| format!("packaging {}", out.display()))?;
                println!("{} (FMI 3.0)", k.model_identifier);
                println!("  binary      {}", lib.display());
                println!("  token       {}", (k.guid)());
                println!("  entries     {}", r.entries.join(", "));
                println!("  fmu         {} ({} bytes)", out.display(), r.bytes);
                return Ok(());
            }
            if let Some(c) = &controller {
                if model.is_some_and(|m| m != Model::All) || library.is_some() {
                    bail!("--controller builds the whole system (no --model other than all, no --library)");
                }
                if !c.is_file() {
                    bail!("--controller {}: no such file", c.display());
                }
                // Refuse a controller that does not fit before building anything.
                ves_device_bridge::ssp::check_controller_fmu(c)
                    .with_context(|| format!("--controller {}", c.display()))?;
            }
            let system_out = if controller.is_some() {
                out.clone()
            } else {
                None
            };
            let out = if controller.is_some() { None } else { out };
            let model = model.unwrap_or(if out.is_some() || library.is_some() {
                Model::Endoscope
            } else {
                Model::All
            });
            let ks = packages(model);
            if ks.len() > 1 && (out.is_some() || library.is_some()) {
                bail!("--out and --library need a single --model (endoscope, rig or controller)");
            }
            let target = pkg::target_dir();
            let profile = if debug { "debug" } else { "release" };
            for k in ks {
                let lib = match &library {
                    Some(l) => l.clone(),
                    None => k
                        .cargo_build(profile, &target, false)
                        .with_context(|| format!("building the {} binary", k.model_identifier))?,
                };
                let out = out.clone().unwrap_or_else(|| k.default_output(&target));
                let r = k
                    .build_fmu(&lib, &out)
                    .with_context(|| format!("packaging {}", out.display()))?;
                println!("{}", k.model_identifier);
                println!("  binary      {}", lib.display());
                println!("  guid        {}", (k.guid)());
                println!("  entries     {}", r.entries.join(", "));
                println!("  fmu         {} ({} bytes)", out.display(), r.bytes);
            }
            if model == Model::All {
                // All three FMUs are in <target>/fmu/: wire them into the co-simulation system.
                let dir = target.join("fmu");
                let ssp = dir.join("VesRigSystem.ssp");
                let r = ves_device_bridge::ssp::build_ssp(&dir, &ssp)
                    .with_context(|| format!("writing {}", ssp.display()))?;
                println!("VesRigSystem");
                println!("  connections {}", r.connections);
                println!("  ssp         {} ({} bytes)", r.path.display(), r.bytes);
                if let Some(c) = &controller {
                    let (r, ctl) = ves_device_bridge::ssp::build_ssp_with_controller(
                        &dir,
                        c,
                        system_out.as_deref(),
                    )
                    .with_context(|| format!("putting {} into the controller slot", c.display()))?;
                    println!("{}", ctl.system_name());
                    println!("  controller  {} ({})", ctl.model_identifier(), c.display());
                    println!("  connections {}", r.connections);
                    println!("  ssp         {} ({} bytes)", r.path.display(), r.bytes);
                }
            }
            Ok(())
        }
    }
}
