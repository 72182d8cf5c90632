//! `ves fmu build`: build the `VesEndoscope` FMU binary with cargo and package
//! `VesEndoscope.fmu` (see `ves_endoscope_fmu::package`).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Subcommand;
use ves_endoscope_fmu::package;

#[derive(Subcommand)]
pub enum FmuAction {
    /// Build the FMU binary (`cargo build -p ves-endoscope-fmu --release`, `$CARGO` if set)
    /// and write `<target dir>/fmu/VesEndoscope.fmu`.
    Build {
        /// Build the binary with the dev profile instead of release.
        #[arg(long)]
        debug: bool,
        /// Output file (default: `<target dir>/fmu/VesEndoscope.fmu`, the target dir being
        /// `$CARGO_TARGET_DIR` or `<workspace>/target`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Package this already built `libves_endoscope_fmu.so` instead of running cargo.
        #[arg(long)]
        library: Option<PathBuf>,
    },
}

pub fn run(action: FmuAction) -> Result<()> {
    match action {
        FmuAction::Build {
            debug,
            out,
            library,
        } => {
            let target = package::target_dir();
            let lib = match library {
                Some(l) => l,
                None => {
                    let profile = if debug { "debug" } else { "release" };
                    package::cargo_build(profile, &target, false)?
                }
            };
            let out = out.unwrap_or_else(|| package::default_output(&target));
            let r = package::build_fmu(&lib, &out)
                .with_context(|| format!("packaging {}", out.display()))?;
            println!("binary        {}", lib.display());
            println!("guid          {}", r.guid);
            println!("entries       {}", r.entries.join(", "));
            println!("fmu           {} ({} bytes)", r.path.display(), r.bytes);
            Ok(())
        }
    }
}
