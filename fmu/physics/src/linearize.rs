//! Linear models of the plant around an operating point: the discrete-time state-space model
//! of the step map, for controller design (`ves linearize`).
//!
//! ```text
//!  x_{k+1} = Φ(x_k, u_k)      one step of h (the scenario's internal step) from the state x_k
//!  y_k     = g(x_k, u_k)      with the inputs u_k held over it; y_k are the outputs of that
//!                             step (what ves run and the co-simulation FMU report at t_{k+1})
//!  δx_{k+1} = A δx_k + B δu_k,   δy_k = C δx_k + D δu_k
//!  A = ∂Φ/∂x, B = ∂Φ/∂u, C = ∂g/∂x, D = ∂g/∂u   at (x*, u*), central differences
//! ```
//!
//! x is the simulation's continuous state ([`Simulation::get_continuous_states`]: scope node
//! positions, segment rolls, deformable-colon node positions); the friction stick/slip flags
//! and the contact laws' memory are held at the operating point's (the model is the
//! plant's response while no contact changes between sticking and sliding). Deviations are
//! from the operating trajectory: at a moving operating point Φ(x*, u*) ≠ x*, and the model
//! describes how a small change of the inputs changes the run from there on.
//!
//! Differences: states by [`STATE_DELTA`], inputs by [`INPUT_DELTA`] — small, because with
//! sticking wall contacts the step response is linear only over micrometres (the FMU's
//! directional derivatives use the same reasoning). Each column costs two probed steps
//! ([`Simulation::probe_with_state`], side-effect free). Only the quasi-static model: in the
//! dynamic one the velocities are states too, and they are not yet exposed.

use crate::error::StepError;
use crate::scenario::ModelMode;
use crate::sim::{DriveInputs, Simulation};

/// Central-difference half-step of a state [m or rad].
pub const STATE_DELTA: f64 = 1e-7;
/// Central-difference half-step of each input of [`DriveInputs::NAMES`]: 0.1 µm, 0.1 µrad,
/// 10 µN, 0.1 µN·m, 0.1 µrad, 0.1 µrad.
pub const INPUT_DELTA: [f64; 6] = [1e-7, 1e-7, 1e-5, 1e-7, 1e-7, 1e-7];

/// A discrete-time linear model (row-major matrices).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    /// Sampling period = the step h [s].
    pub dt: f64,
    /// Time of the operating point [s].
    pub time: f64,
    /// Input indices into [`DriveInputs::NAMES`] and their operating values u*.
    pub inputs: Vec<usize>,
    pub u0: Vec<f64>,
    /// Output names ([`crate::StepOutputs::scalar`]) and their values y* = g(x*, u*).
    pub outputs: Vec<String>,
    pub y0: Vec<f64>,
    /// The operating state x*.
    pub x0: Vec<f64>,
    /// n×n, n×m, p×n, p×m.
    pub a: Vec<Vec<f64>>,
    pub b: Vec<Vec<f64>>,
    pub c: Vec<Vec<f64>>,
    pub d: Vec<Vec<f64>>,
}

impl LinearModel {
    /// Number of states.
    #[must_use]
    pub fn n_states(&self) -> usize {
        self.x0.len()
    }

    /// The deviation outputs δy_0 … δy_{k−1} of the model started at δx = 0 under the input
    /// deviations `du[k]` (one row per step, one column per input).
    #[must_use]
    pub fn simulate(&self, du: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let n = self.n_states();
        let mut x = vec![0.0; n];
        let mut ys = Vec::with_capacity(du.len());
        for u in du {
            let mv = |m: &Vec<Vec<f64>>, v: &[f64]| -> Vec<f64> {
                m.iter()
                    .map(|row| row.iter().zip(v).map(|(a, b)| a * b).sum())
                    .collect()
            };
            let (cx, dxu) = (mv(&self.c, &x), mv(&self.d, u));
            ys.push(cx.iter().zip(&dxu).map(|(a, b)| a + b).collect());
            let (ax, bu) = (mv(&self.a, &x), mv(&self.b, u));
            x = ax.iter().zip(&bu).map(|(a, b)| a + b).collect();
        }
        ys
    }
}

/// Why a linearization failed.
#[derive(Debug, thiserror::Error)]
pub enum LinearizeError {
    #[error("linearization needs the quasi-static model (the dynamic model's velocities are states that are not exposed)")]
    Dynamic,
    #[error("unknown output \"{0}\" (outputs are named as the endoscope FMU's Real outputs: handle_force, handle_torque, insertion_depth_actual, roll_angle_actual, tip_position[1..3], …)")]
    UnknownOutput(String),
    #[error("input index {0} is not one of the six drive inputs")]
    UnknownInput(usize),
    #[error("a probed step failed at the operating point: {0}")]
    Step(#[from] StepError),
}

/// The linear model of `sim`'s step map at its current state with the inputs `u0` held over a
/// step of `h`, for the inputs `inputs` (indices into [`DriveInputs::NAMES`]) and the outputs
/// `outputs` (names of [`crate::StepOutputs::scalar`]). The simulation is left as it was.
pub fn linearize(
    sim: &mut Simulation,
    h: f64,
    u0: &DriveInputs,
    inputs: &[usize],
    outputs: &[String],
) -> Result<LinearModel, LinearizeError> {
    if sim.scenario().mode == ModelMode::Dynamic {
        return Err(LinearizeError::Dynamic);
    }
    if let Some(&k) = inputs.iter().find(|&&k| k >= DriveInputs::NAMES.len()) {
        return Err(LinearizeError::UnknownInput(k));
    }
    let probe0 = sim.outputs().clone();
    if let Some(o) = outputs.iter().find(|o| probe0.scalar(o).is_none()) {
        return Err(LinearizeError::UnknownOutput(o.clone()));
    }
    let n = sim.n_states();
    let mut x0 = vec![0.0; n];
    sim.get_continuous_states(&mut x0);
    let read = |o: &crate::StepOutputs| -> Vec<f64> {
        outputs
            .iter()
            .map(|name| o.scalar(name).unwrap_or(f64::NAN))
            .collect()
    };
    let mut end = vec![0.0; n];
    // One probed step from state x with inputs u: (Φ, g).
    let mut eval = |sim: &mut Simulation,
                    x: &[f64],
                    u: &DriveInputs|
     -> Result<(Vec<f64>, Vec<f64>), LinearizeError> {
        sim.set_continuous_states(x)?;
        let o = sim.probe_with_state(h, u, Some(&mut end))?;
        Ok((end.clone(), read(&o)))
    };
    let (_, y0) = eval(sim, &x0, u0)?;
    let p = outputs.len();
    let m = inputs.len();
    let mut a = vec![vec![0.0; n]; n];
    let mut c = vec![vec![0.0; n]; p];
    let mut b = vec![vec![0.0; m]; n];
    let mut d = vec![vec![0.0; m]; p];
    let mut x = x0.clone();
    let r = (|| {
        for j in 0..n {
            x[j] = x0[j] + STATE_DELTA;
            let (fp, gp) = eval(sim, &x, u0)?;
            x[j] = x0[j] - STATE_DELTA;
            let (fm, gm) = eval(sim, &x, u0)?;
            x[j] = x0[j];
            for i in 0..n {
                a[i][j] = (fp[i] - fm[i]) / (2.0 * STATE_DELTA);
            }
            for i in 0..p {
                c[i][j] = (gp[i] - gm[i]) / (2.0 * STATE_DELTA);
            }
        }
        for (j, &k) in inputs.iter().enumerate() {
            let delta = INPUT_DELTA[k];
            let (mut up, mut um) = (*u0, *u0);
            up.set(k, u0.get(k) + delta);
            um.set(k, u0.get(k) - delta);
            let (fp, gp) = eval(sim, &x0, &up)?;
            let (fm, gm) = eval(sim, &x0, &um)?;
            for i in 0..n {
                b[i][j] = (fp[i] - fm[i]) / (2.0 * delta);
            }
            for i in 0..p {
                d[i][j] = (gp[i] - gm[i]) / (2.0 * delta);
            }
        }
        Ok::<(), LinearizeError>(())
    })();
    // Leave the simulation at the operating point whatever happened.
    sim.set_continuous_states(&x0)?;
    r?;
    Ok(LinearModel {
        dt: h,
        time: sim.time(),
        inputs: inputs.to_vec(),
        u0: inputs.iter().map(|&k| u0.get(k)).collect(),
        outputs: outputs.to_vec(),
        y0,
        x0,
        a,
        b,
        c,
        d,
    })
}
