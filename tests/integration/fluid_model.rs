//! The fluid-model seam (`swellsph::fluid::FluidModel`): a model with a per-particle state of its
//! own runs through the solver, which initialises the state, advances it once per step through
//! the model, and carries it through the checkpoint state.
//!
//! The model here counts the stress passes each particle has seen and returns a zero elastic
//! stress, so that the flow must be the Newtonian one to the last bit while its state shows the
//! solver's handling of it.

use crate::common;

use nalgebra::{Matrix2, Vector2};
use swellsph::fluid::{FluidModel, Newtonian};
use swellsph::methods::WallVelocity;

/// A Newtonian fluid that counts, per particle, the stress passes it has been through.
#[derive(Clone, Copy, Debug)]
struct Counting {
    mu: f64,
}

impl FluidModel for Counting {
    type State = u32;

    fn viscosity(&self) -> f64 {
        self.mu
    }

    fn is_elastic(&self) -> bool {
        true
    }

    fn rate_coefficient(&self) -> f64 {
        0.0
    }

    fn elastic_stress(
        &self,
        _l: &Matrix2<f64>,
        state: &mut u32,
        _dt: f64,
        _lagged: bool,
    ) -> Matrix2<f64> {
        *state += 1;
        Matrix2::zeros()
    }

    fn expanded_divergence(
        &self,
        _l: &Matrix2<f64>,
        _g: &[Matrix2<f64>; 2],
        _state: &mut u32,
        _grad_state: &mut [Matrix2<f64>; 2],
        _dt: f64,
    ) -> Option<(Vector2<f64>, Matrix2<f64>)> {
        None
    }
}

fn params() -> swellsph::solver::SphParams {
    common::channel_params(50.0, Vector2::new(2.0, 0.0), 3, WallVelocity::Extrapolate)
}

#[test]
fn a_model_with_its_own_state_is_advanced_once_per_step_and_checkpointed() {
    let (dt, steps) = (2e-6, 5u32);
    let mut counting = common::closed_channel(Counting { mu: 1.0 }, params());
    let mut newtonian = common::closed_channel(Newtonian { mu: 1.0 }, params());
    assert!(counting.pipeline().contains(&"stress"));
    assert!(
        counting.state().model.iter().all(|&k| k == 0),
        "at rest: Default"
    );
    for _ in 0..steps {
        counting.step(dt).unwrap();
        newtonian.step(dt).unwrap();
    }
    let state = counting.state();
    assert_eq!(state.model.len(), counting.particles.len());
    assert!(
        state.model.iter().all(|&k| k == steps),
        "every particle's state advanced once per step"
    );
    // A zero elastic stress leaves the Newtonian flow, bit for bit (and the flow is not at rest).
    assert_eq!(counting.particles.v, newtonian.particles.v);
    assert!(counting.particles.v.iter().any(|v| v.x > 0.0));
    // The state goes through a restore: one more step continues the count from it.
    let mut resumed = common::closed_channel(Counting { mu: 1.0 }, params());
    resumed.restore(state).unwrap();
    resumed.step(dt).unwrap();
    assert!(resumed.state().model.iter().all(|&k| k == steps + 1));
}
