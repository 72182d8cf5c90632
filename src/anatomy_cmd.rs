//! `ves anatomy import|export`: patient centrelines with lumen radius (CSV, JSON, VTK `.vtp`;
//! `ves_physics::anatomy`) to a scenario's `[colon]` fragment, and a scenario's colon back to
//! a file.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Subcommand, ValueEnum};
use ves_physics::anatomy::{self, Anatomy, Format, ImportOptions, Units};
use ves_physics::colon::Tube;
use ves_physics::scenario::AnatomyCurve;

/// Length unit of a file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum UnitArg {
    M,
    Mm,
}

impl From<UnitArg> for Units {
    fn from(u: UnitArg) -> Units {
        match u {
            UnitArg::M => Units::Metre,
            UnitArg::Mm => Units::Millimetre,
        }
    }
}

/// File format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    Csv,
    Json,
    Vtp,
}

/// The explicit centreline kind of the fragment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CurveArg {
    Spline,
    Polyline,
}

#[derive(Subcommand)]
pub enum AnatomyAction {
    /// Read a centreline with lumen radius (.csv with x,y,z,r columns, .json, or a VMTK /
    /// 3D Slicer .vtp with the MaximumInscribedSphereRadius array), check it, optionally
    /// smooth and resample it, and write the scenario `[colon]` fragment (centreline and
    /// radius table; to stdout without --out) and a summary.
    Import {
        file: PathBuf,
        /// Units of the file's coordinates and radii (a .json file may carry its own).
        #[arg(long, value_enum)]
        units: Option<UnitArg>,
        /// Resample at this arc-length spacing [m].
        #[arg(long)]
        spacing: Option<f64>,
        /// Gaussian smoothing, standard deviation in arc length [m].
        #[arg(long)]
        smoothing: Option<f64>,
        /// Centreline kind of the fragment.
        #[arg(long, value_enum, default_value = "spline")]
        curve: CurveArg,
        /// Write the fragment to this file (the summary then goes to stdout).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Write a scenario's colon centreline (the tube's sampled polyline from the anus) with
    /// its lumen radius to a file that `ves anatomy import` reads back.
    Export {
        scenario: PathBuf,
        #[arg(long, value_enum)]
        format: FormatArg,
        /// Output file.
        #[arg(long)]
        out: PathBuf,
        /// Units to write.
        #[arg(long, value_enum, default_value = "m")]
        units: UnitArg,
        /// Resample at this arc-length spacing [m] (default: the tube's own samples).
        #[arg(long)]
        spacing: Option<f64>,
    },
}

pub fn run(action: AnatomyAction) -> Result<()> {
    match action {
        AnatomyAction::Import {
            file,
            units,
            spacing,
            smoothing,
            curve,
            out,
        } => import(&file, units, spacing, smoothing, curve, out.as_deref()),
        AnatomyAction::Export {
            scenario,
            format,
            out,
            units,
            spacing,
        } => export(&scenario, format, &out, units.into(), spacing),
    }
}

fn summary(a: &Anatomy) -> String {
    let (lo, hi) = a.radius_range();
    format!(
        "{} points, length {:.4} m, lumen radius {:.4}..{:.4} m",
        a.points.len(),
        a.length(),
        lo,
        hi
    )
}

fn import(
    file: &Path,
    units: Option<UnitArg>,
    spacing: Option<f64>,
    smoothing: Option<f64>,
    curve: CurveArg,
    out: Option<&Path>,
) -> Result<()> {
    let bytes = std::fs::read(file).with_context(|| format!("cannot read {}", file.display()))?;
    let a = anatomy::import(
        &file.display().to_string(),
        &bytes,
        &ImportOptions {
            units: units.map(Units::from),
            spacing,
            smoothing,
        },
    )?;
    let curve = match curve {
        CurveArg::Spline => AnatomyCurve::Spline,
        CurveArg::Polyline => AnatomyCurve::Polyline,
    };
    let fragment = format!(
        "# From {} ({}); `ves anatomy import`.\n{}",
        file.display(),
        summary(&a),
        a.colon_fragment(curve)
    );
    match out {
        Some(o) => {
            std::fs::write(o, &fragment)
                .with_context(|| format!("cannot write {}", o.display()))?;
            println!("{}: {}", file.display(), summary(&a));
            println!("wrote {}", o.display());
        }
        None => {
            print!("{fragment}");
            eprintln!("{}: {}", file.display(), summary(&a));
        }
    }
    Ok(())
}

fn export(
    scenario: &Path,
    format: FormatArg,
    out: &Path,
    units: Units,
    spacing: Option<f64>,
) -> Result<()> {
    let sc = crate::run_cmd::load_scenario(Some(scenario), None)?;
    let tube = Tube::new(&sc.colon, sc.scope.radius, 0.0);
    // The colon part of the tube: its vertices from the anus (index 1) on.
    let pts = &tube.points()[1..];
    let s = &tube.arc_lengths()[1..];
    let mut a = Anatomy {
        points: pts.iter().map(|p| [p.x, p.y, p.z]).collect(),
        radius: s.iter().map(|&s| tube.colon_radius(s)).collect(),
    };
    if let Some(ds) = spacing {
        if !(ds.is_finite() && ds > 0.0 && ds <= a.length() / 2.0) {
            bail!(
                "--spacing {ds}: a length > 0 and <= half the colon ({:.4} m)",
                a.length()
            );
        }
        a = a.resampled(ds);
    }
    let format = match format {
        FormatArg::Csv => Format::Csv,
        FormatArg::Json => Format::Json,
        FormatArg::Vtp => Format::Vtp,
    };
    std::fs::write(out, a.write(format, units))
        .with_context(|| format!("cannot write {}", out.display()))?;
    println!(
        "{}: {} -> {}",
        scenario.display(),
        summary(&a),
        out.display()
    );
    Ok(())
}
