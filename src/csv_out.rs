//! CSV output of step results, by column group (`output.fields` of the scenario).
//!
//! The `colon` group (a deformable colon, `[colon.body]`, only): the colon node positions
//! `colon_node_{i}_x/y/z` [m] (node 0 at the anus), [`MAX_TETHER_STRETCH`] [m] (the largest
//! displacement of a tethered node from rest: the mesentery's stretch) and
//! [`COLON_ELASTIC_ENERGY`] [J] (axial, bending and tethers).
//!
//! The `metrics` group: the trainee metrics of [`ves_physics::metrics`], one column per
//! [`METRIC_FIELDS`] entry under its name (the FMU's outputs have the same names).

use std::io::Write;

use anyhow::Result;
use ves_live::capture::node_contact_states;
use ves_live::columns;
use ves_physics::metrics::METRIC_FIELDS;
use ves_physics::StepOutputs;

/// Output group of the trainee metrics.
pub const METRICS: &str = "metrics";
/// Output group of the deformable colon.
pub const COLON: &str = "colon";
/// Column of the largest tether stretch [m] (`colon` group).
pub const MAX_TETHER_STRETCH: &str = "max_tether_stretch";
/// Column of the colon body's elastic energy [J] (`colon` group).
pub const COLON_ELASTIC_ENERGY: &str = "colon_elastic_energy";

/// `colon_node_{i}_x`, `colon_node_{i}_y`, `colon_node_{i}_z` [m].
#[must_use]
pub fn colon_node(i: usize) -> [String; 3] {
    ["x", "y", "z"].map(|c| format!("colon_node_{i}_{c}"))
}

/// Writes [`StepOutputs`] rows with the selected column groups.
pub struct CsvWriter<W: Write> {
    w: W,
    fields: Vec<String>,
    n_nodes: usize,
    n_colon_nodes: usize,
}

impl<W: Write> CsvWriter<W> {
    /// A writer of the groups `fields` for a scope of `n_nodes` nodes and a colon body of
    /// `n_colon_nodes` nodes (0: a rigid colon, which has no `colon` group).
    pub fn new(w: W, fields: &[String], n_nodes: usize, n_colon_nodes: usize) -> Self {
        CsvWriter {
            w,
            fields: fields.to_vec(),
            n_nodes,
            n_colon_nodes,
        }
    }

    fn has(&self, g: &str) -> bool {
        self.fields.iter().any(|f| f == g)
    }

    /// Column names.
    pub fn columns(&self) -> Vec<String> {
        let mut c = vec!["time".to_string()];
        if self.has("handle") {
            c.extend(
                [
                    "handle_force",
                    "handle_torque",
                    "insertion_depth",
                    "roll_angle",
                    "colon_axial_force",
                    "colon_force",
                ]
                .map(String::from),
            );
        }
        if self.has("wrench") {
            c.extend(
                [
                    "wrench_fx",
                    "wrench_fy",
                    "wrench_fz",
                    "wrench_mx",
                    "wrench_my",
                    "wrench_mz",
                ]
                .map(String::from),
            );
        }
        if self.has("tip") {
            c.extend(["tip_x", "tip_y", "tip_z", "tip_dx", "tip_dy", "tip_dz"].map(String::from));
        }
        if self.has("energy") {
            c.extend(
                [
                    "elastic_energy",
                    "wall_energy",
                    "kinetic_energy",
                    "dissipated_power",
                    "input_power",
                ]
                .map(String::from),
            );
        }
        if self.has("solver") {
            c.extend(
                [
                    "solver_iterations",
                    "solver_status",
                    "solver_time",
                    "halved_retries",
                    "energy_retries",
                    "energy_gain_steps",
                ]
                .map(String::from),
            );
        }
        if self.has("contacts") {
            c.extend(["contact_count", "max_contact_force", "max_penetration"].map(String::from));
            for i in 0..self.n_nodes {
                c.push(format!("contact_force_{i}"));
            }
        }
        if self.has(columns::NODES) {
            for i in 0..self.n_nodes {
                c.extend(columns::node(i));
            }
        }
        if self.has(columns::CONTACT_VECTORS) {
            for i in 0..self.n_nodes {
                c.extend(columns::contact_vector(i));
            }
        }
        if self.has(COLON) {
            for i in 0..self.n_colon_nodes {
                c.extend(colon_node(i));
            }
            c.extend([MAX_TETHER_STRETCH, COLON_ELASTIC_ENERGY].map(String::from));
        }
        if self.has(METRICS) {
            c.extend(METRIC_FIELDS.iter().map(|f| f.name.to_owned()));
        }
        c
    }

    pub fn header(&mut self) -> Result<()> {
        let cols = self.columns();
        writeln!(self.w, "{}", cols.join(","))?;
        Ok(())
    }

    pub fn row(&mut self, o: &StepOutputs) -> Result<()> {
        let mut v: Vec<f64> = vec![o.time];
        if self.has("handle") {
            v.extend([
                o.handle_force,
                o.handle_torque,
                o.insertion_depth,
                o.roll_angle,
                o.colon_axial_force,
                o.colon_force.norm(),
            ]);
        }
        if self.has("wrench") {
            v.extend(o.handle_wrench);
        }
        if self.has("tip") {
            v.extend(o.tip_position.iter());
            v.extend(o.tip_direction.iter());
        }
        if self.has("energy") {
            v.extend([
                o.elastic_energy,
                o.wall_energy,
                o.kinetic_energy,
                o.dissipated_power,
                o.input_power,
            ]);
        }
        if self.has("solver") {
            v.extend([
                f64::from(o.solver_iterations),
                f64::from(o.solver_status.code()),
                o.solver_time,
                o.halved_retries as f64,
                o.energy_retries as f64,
                o.energy_gain_steps as f64,
            ]);
        }
        if self.has("contacts") {
            v.extend([
                o.contact_count as f64,
                o.max_contact_force,
                o.max_penetration,
            ]);
            for i in 0..self.n_nodes {
                v.push(o.node_contact_force.get(i).map_or(0.0, |f| f.norm()));
            }
        }
        if self.has(columns::NODES) {
            for i in 0..self.n_nodes {
                let p = o.nodes.get(i).copied().unwrap_or_default();
                v.extend([p.x, p.y, p.z]);
            }
        }
        if self.has(columns::CONTACT_VECTORS) {
            let states = node_contact_states(o, self.n_nodes);
            for (i, st) in states.iter().enumerate() {
                let f = o.node_contact_force.get(i).copied().unwrap_or_default();
                v.extend([f.x, f.y, f.z, f64::from(*st)]);
            }
        }
        if self.has(COLON) {
            for i in 0..self.n_colon_nodes {
                let p = o.colon_nodes.get(i).copied().unwrap_or_default();
                v.extend([p.x, p.y, p.z]);
            }
            v.extend([o.max_tether_stretch, o.colon_elastic_energy]);
        }
        if self.has(METRICS) {
            v.extend((0..METRIC_FIELDS.len()).map(|k| o.metrics.value(k)));
        }
        let s: Vec<String> = v.iter().map(|x| format!("{x:.9e}")).collect();
        writeln!(self.w, "{}", s.join(","))?;
        Ok(())
    }

    pub fn flush(&mut self) -> Result<()> {
        self.w.flush()?;
        Ok(())
    }
}
