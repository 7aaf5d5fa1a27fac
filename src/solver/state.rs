//! The state of a solver that carries over between steps, for checkpoints: capture and restore.

use super::{OpenBoundaryInfo, Sph};
use crate::fluid::FluidModel;
use crate::kernel::Kernel;
use crate::particles::Particles;
use nalgebra::{Matrix2, Vector2};

/// Everything of a solver that carries over from one step to the next, for checkpoints: the
/// particles, the clock, the rates the predictor of the next step uses (`v̂`, `k = Dρ/Dt`), the
/// fluid model's per-particle state and the stresses, the number density the next free-surface
/// detection reads, the body force (a die's controller changes it) and the ISPH guard's
/// reference `n0`. Scratch (cell lists, neighbour lists, pair terms, buffers) is not part of it:
/// each step recomputes it before reading it. A solver restored from its state continues to the
/// same bits as the original (tested, `tests/integration/checkpoint.rs`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(bound(
    serialize = "S: serde::Serialize",
    deserialize = "S: serde::de::DeserializeOwned"
))]
pub struct SolverState<S> {
    /// The particles.
    pub particles: Particles,
    /// Time \[s\].
    pub time: f64,
    /// Steps taken.
    pub steps: usize,
    /// Pair interactions visited so far.
    pub pair_visits: u64,
    /// Largest density deviation seen.
    pub max_density_deviation_seen: f64,
    /// The guard's escape box (from the initial particles).
    pub escape_box: (Vector2<f64>, Vector2<f64>),
    /// Body force \[m/s²\].
    pub body_force: Vector2<f64>,
    /// XSPH velocity v̂ of the last corrector.
    pub v_hat: Vec<Vector2<f64>>,
    /// Density rate of the last corrector.
    pub drho: Vec<f64>,
    /// Velocities seen by the sums (boundary: extrapolated).
    pub v_eff: Vec<Vector2<f64>>,
    /// The fluid model's per-particle state ([`crate::fluid::FluidModel::State`]).
    pub model: Vec<S>,
    /// Total stress of the last step.
    pub stress: Vec<Matrix2<f64>>,
    /// Elastic stress of the last step.
    pub eps: Vec<Matrix2<f64>>,
    /// Acceleration of the last step.
    pub acc: Vec<Vector2<f64>>,
    /// Expanded stress divergence of the last step (Case 4).
    pub div_t: Vec<Vector2<f64>>,
    /// Gradient of the lagged A (Case 4).
    pub grad_a_prev: Vec<[Matrix2<f64>; 2]>,
    /// Number density of the last corrector.
    pub number_density: Vec<f64>,
    /// Whether `number_density` is current.
    pub number_density_valid: bool,
    /// Free-surface flags of the last step.
    pub surface: Vec<bool>,
    /// Open-boundary traffic of the last step.
    pub open_info: OpenBoundaryInfo,
    /// ISPH: the number-density reference of the guard, once set.
    pub n0: Option<f64>,
}

/// Why a state cannot be restored into a solver.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StateError {
    /// An array of the state has a length other than the particle count.
    #[error("checkpoint state: `{field}` has {len} entries for {particles} particles")]
    Length {
        /// Which array.
        field: &'static str,
        /// Its length.
        len: usize,
        /// The particle count.
        particles: usize,
    },
    /// An ISPH state restored into a WSPH solver or the reverse.
    #[error("checkpoint state: the state is of an {state} solver, the scene's is {solver}")]
    Solver {
        /// The state's solver kind.
        state: &'static str,
        /// The solver's kind.
        solver: &'static str,
    },
}

impl<K: Kernel, M: FluidModel> Sph<K, M> {
    /// The state that carries over between steps (see [`SolverState`]).
    pub fn state(&self) -> SolverState<M::State> {
        SolverState {
            particles: self.particles.clone(),
            time: self.time,
            steps: self.steps,
            pair_visits: self.pair_visits,
            max_density_deviation_seen: self.max_density_deviation_seen,
            escape_box: self.escape_box,
            body_force: self.params.body_force,
            v_hat: self.v_hat.clone(),
            drho: self.drho.clone(),
            v_eff: self.v_eff.clone(),
            model: self.model_state.clone(),
            stress: self.stress.clone(),
            eps: self.eps.clone(),
            acc: self.acc.clone(),
            div_t: self.div_t.clone(),
            grad_a_prev: self.grad_a_prev.clone(),
            number_density: self.number_density.clone(),
            number_density_valid: self.number_density_valid,
            surface: self.surface.clone(),
            open_info: self.open_info,
            n0: self.projection.as_ref().and_then(|p| p.n0),
        }
    }

    /// Continues from `state` (of a solver built from the same scene): afterwards every step is
    /// the one the solver that wrote the state would have taken. Checks the array lengths and the
    /// solver kind; the solver is unchanged on an error.
    pub fn restore(&mut self, state: SolverState<M::State>) -> Result<(), StateError> {
        let n = state.particles.len();
        let lengths: [(&'static str, usize); 18] = [
            ("particles.x", state.particles.x.len()),
            ("particles.v", state.particles.v.len()),
            ("particles.rho", state.particles.rho.len()),
            ("particles.mass", state.particles.mass.len()),
            ("particles.p", state.particles.p.len()),
            ("particles.kind", state.particles.kind.len()),
            ("particles.mirror", state.particles.mirror.len()),
            ("v_hat", state.v_hat.len()),
            ("drho", state.drho.len()),
            ("v_eff", state.v_eff.len()),
            ("model", state.model.len()),
            ("stress", state.stress.len()),
            ("eps", state.eps.len()),
            ("acc", state.acc.len()),
            ("div_t", state.div_t.len()),
            ("grad_a_prev", state.grad_a_prev.len()),
            ("number_density", state.number_density.len()),
            ("surface", state.surface.len()),
        ];
        for (field, len) in lengths {
            if len != n {
                return Err(StateError::Length {
                    field,
                    len,
                    particles: n,
                });
            }
        }
        let kind = |isph: bool| if isph { "ISPH" } else { "WSPH" };
        let isph = self.projection.is_some();
        if state.n0.is_some() && !isph {
            return Err(StateError::Solver {
                state: kind(true),
                solver: kind(isph),
            });
        }
        self.particles = state.particles;
        self.time = state.time;
        self.steps = state.steps;
        self.pair_visits = state.pair_visits;
        self.max_density_deviation_seen = state.max_density_deviation_seen;
        self.escape_box = state.escape_box;
        self.params.body_force = state.body_force;
        self.v_hat = state.v_hat;
        self.drho = state.drho;
        self.v_eff = state.v_eff;
        self.model_state = state.model;
        self.stress = state.stress;
        self.eps = state.eps;
        self.acc = state.acc;
        self.div_t = state.div_t;
        self.grad_a_prev = state.grad_a_prev;
        self.number_density = state.number_density;
        self.number_density_valid = state.number_density_valid;
        self.surface = state.surface;
        self.open_info = state.open_info;
        // Per-particle scratch kept in step with the particles by the open boundaries; each
        // pass writes it before reading it.
        self.vx.resize(n, 0.0);
        self.vy.resize(n, 0.0);
        self.fluid_flag.resize(n, false);
        if let Some(p) = self.projection.as_mut() {
            p.n0 = state.n0;
        }
        Ok(())
    }
}
