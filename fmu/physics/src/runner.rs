//! Running a scenario to its end: fixed internal steps, scripted drive, running summary.
//! Pure (no I/O): records go to a caller-supplied sink.

use crate::error::{ScenarioError, StepError};
use crate::expert::Expert;
use crate::outputs::StepOutputs;
use crate::scenario::Scenario;
use crate::sim::Simulation;

/// Summary of a run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RunSummary {
    /// Internal steps taken.
    pub steps: u64,
    /// Simulated time [s].
    pub sim_time: f64,
    /// Peak |handle force| [N].
    pub peak_handle_force: f64,
    /// Mean |handle force| over steps [N].
    pub mean_handle_force: f64,
    /// Peak |handle torque| [N·m].
    pub peak_handle_torque: f64,
    /// Final tip position [m].
    pub final_tip: [f64; 3],
    /// Final insertion depth [m].
    pub final_depth: f64,
    /// Solves accepted as `AlmostSolved`.
    pub almost_solved: u64,
    /// Halved-step retries after a solver failure.
    pub retries: u64,
    /// Steps redone as halves by the energy guard.
    pub energy_retries: u64,
    /// Steps accepted although they gained energy (at the last halving level).
    pub energy_gain_steps: u64,
    /// Mean interior-point iterations per step.
    pub mean_iterations: f64,
}

/// Drives a [`Simulation`] through its scenario.
#[derive(Debug)]
pub struct Runner {
    pub sim: Simulation,
    /// The scripted expert, when the scenario's drive has one.
    expert: Option<Expert>,
    steps_total: u64,
    summary: RunSummary,
    force_sum: f64,
    iter_sum: f64,
}

impl Runner {
    /// Builds the simulation of `scenario`; refuses an insertion schedule that leaves the
    /// scope's length within the run ([`Scenario::check_insertion_range`]).
    pub fn new(scenario: &Scenario) -> Result<Runner, ScenarioError> {
        scenario.check_insertion_range()?;
        let sim = Simulation::new(scenario)?;
        let expert = scenario
            .drive
            .expert
            .as_ref()
            .map(|spec| Expert::new(spec, &sim));
        let steps_total = (scenario.duration / scenario.internal_step)
            .round()
            .max(1.0) as u64;
        Ok(Runner {
            sim,
            expert,
            steps_total,
            summary: RunSummary::default(),
            force_sum: 0.0,
            iter_sum: 0.0,
        })
    }

    /// The scripted expert of the run, if any.
    #[must_use]
    pub fn expert(&self) -> Option<&Expert> {
        self.expert.as_ref()
    }

    /// Number of internal steps the whole run takes (at most: a scripted expert ends the run
    /// once it has held its target).
    #[must_use]
    pub fn total_steps(&self) -> u64 {
        self.steps_total
    }

    /// Takes one scripted internal step and updates the summary.
    pub fn step(&mut self) -> Result<&StepOutputs, StepError> {
        let h = self.sim.scenario().internal_step;
        // Step k ends exactly at (k+1)·h (no accumulated rounding in the drive programs).
        let k = self.summary.steps;
        let t_end = (k + 1) as f64 * h;
        let h_eff = t_end - self.sim.time();
        let inp = match &mut self.expert {
            Some(e) => e.inputs(t_end, h_eff, &self.sim),
            None => self.sim.inputs_at(t_end),
        };
        let out = self.sim.step(h_eff, &inp)?;
        let s = &mut self.summary;
        s.steps += 1;
        s.sim_time = out.time;
        s.peak_handle_force = s.peak_handle_force.max(out.handle_force.abs());
        s.peak_handle_torque = s.peak_handle_torque.max(out.handle_torque.abs());
        self.force_sum += out.handle_force.abs();
        self.iter_sum += f64::from(out.solver_iterations);
        s.mean_handle_force = self.force_sum / s.steps as f64;
        s.mean_iterations = self.iter_sum / s.steps as f64;
        s.final_tip = [out.tip_position.x, out.tip_position.y, out.tip_position.z];
        s.final_depth = out.insertion_depth;
        let st = self.sim.stats();
        s.almost_solved = st.almost_solved;
        s.retries = st.halved_retries;
        s.energy_retries = st.energy_retries;
        s.energy_gain_steps = st.energy_gain_steps;
        Ok(self.sim.outputs())
    }

    /// Whether the run reached its duration, or its scripted expert its target.
    #[must_use]
    pub fn done(&self) -> bool {
        self.summary.steps >= self.steps_total
            || self
                .expert
                .as_ref()
                .is_some_and(|e| e.finished(self.sim.time()))
    }

    /// Runs to the end, handing every `output.every`-th step (and the last) to `sink`.
    pub fn run(
        &mut self,
        mut sink: impl FnMut(&StepOutputs, &Simulation),
    ) -> Result<RunSummary, StepError> {
        let every = self.sim.scenario().output.every as u64;
        sink(self.sim.outputs(), &self.sim);
        while !self.done() {
            self.step()?;
            if self.summary.steps.is_multiple_of(every) || self.done() {
                sink(self.sim.outputs(), &self.sim);
            }
        }
        Ok(self.summary)
    }

    /// Summary so far.
    #[must_use]
    pub fn summary(&self) -> RunSummary {
        self.summary
    }
}
