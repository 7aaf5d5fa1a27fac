//! A solver restored from its saved state continues to the same bits (the
//! solver half of checkpoint and resume). Each case runs a scene's solver for some steps, saves
//! its state through JSON text (as a checkpoint file holds it), restores it into a solver freshly
//! built from the same scene, and steps both on: every particle field must agree bit for bit.

use swellsph::fluid::SecondOrderFluid;
use swellsph::kernel::QuinticSpline;
use swellsph::run::scene_solver;
use swellsph::scene::Scene;
use swellsph::solver::{SolverState, StateError};

fn law(scene: &Scene) -> SecondOrderFluid {
    scene.second_order_fluid()
}

use crate::common::COARSE_DIE;

/// Steps `before` steps, saves, restores into a fresh solver, and steps both `after` more.
fn resumes_to_the_same_bits(name: &str, sets: &[&str], before: usize, after: usize, open: bool) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scene = Scene::load(name, &sets).unwrap();
    let dt = scene.derived().dt;
    let mut original = scene_solver(&scene, QuinticSpline, law(&scene));
    for k in 0..before {
        original.step(dt).unwrap();
        if k == before / 2 {
            // As a die's controller does between steps.
            original.params.body_force.x *= 1.1;
        }
    }
    let text = serde_json::to_string(&original.state()).unwrap();
    let state: SolverState<nalgebra::Matrix2<f64>> = serde_json::from_str(&text).unwrap();
    assert!(
        state == original.state(),
        "{name}: the JSON round trip is not exact"
    );
    let mut resumed = scene_solver(&scene, QuinticSpline, law(&scene));
    if open {
        // The die's open boundaries have moved particles in and out by now: the restored state
        // has another particle count than the fresh solver it is restored into.
        assert_ne!(state.particles.len(), resumed.particles.len(), "{name}");
    }
    resumed.restore(state).unwrap();
    for _ in 0..after {
        original.step(dt).unwrap();
        resumed.step(dt).unwrap();
    }
    let (a, b) = (&original.particles, &resumed.particles);
    assert!(!a.is_empty());
    let bits = |v: &[nalgebra::Vector2<f64>]| -> Vec<[u64; 2]> {
        v.iter().map(|x| [x.x.to_bits(), x.y.to_bits()]).collect()
    };
    let sbits = |v: &[f64]| -> Vec<u64> { v.iter().map(|x| x.to_bits()).collect() };
    assert_eq!(a.len(), b.len(), "{name}: particle count");
    assert!(bits(&a.x) == bits(&b.x), "{name}: positions differ");
    assert!(bits(&a.v) == bits(&b.v), "{name}: velocities differ");
    assert!(sbits(&a.rho) == sbits(&b.rho), "{name}: densities differ");
    assert!(sbits(&a.p) == sbits(&b.p), "{name}: pressures differ");
    assert!(a.kind == b.kind, "{name}: kinds differ");
    assert!(original.state() == resumed.state(), "{name}: states differ");
}

#[test]
fn a_restored_second_order_channel_continues_to_the_same_bits() {
    resumes_to_the_same_bits("channel-second-order-coarse", &[], 20, 20, false);
}

#[test]
fn a_restored_die_continues_to_the_same_bits() {
    // Open boundaries (particles inserted and removed: the restored solver starts from another
    // particle count than the fresh one), free surface, elastic stress, lagged A.
    resumes_to_the_same_bits("die-swell", &COARSE_DIE, 600, 200, true);
}

#[test]
fn a_restored_re_sorting_die_continues_to_the_same_bits() {
    // The storage re-sorted by cell every 10 steps: saved at step 55, between two re-sorts, the
    // restored solver re-sorts at 60, 70, 80, 90 as the original does.
    let mut sets = COARSE_DIE.to_vec();
    sets.push("solver.reorder_interval=10");
    resumes_to_the_same_bits("die-swell", &sets, 55, 40, false);
}

#[test]
fn a_restored_isph_die_continues_to_the_same_bits() {
    let mut sets = COARSE_DIE.to_vec();
    sets.push("solver.kind=\"isph\"");
    resumes_to_the_same_bits("die-swell", &sets, 30, 30, false);
}

#[test]
fn a_state_with_a_short_array_or_of_another_solver_is_refused() {
    let scene = Scene::load("channel-second-order-coarse", &[]).unwrap();
    let mut solver = scene_solver(&scene, QuinticSpline, law(&scene));
    let mut state = solver.state();
    state.drho.pop();
    let e = solver.restore(state).unwrap_err();
    assert!(matches!(e, StateError::Length { field: "drho", .. }), "{e}");
    let mut state = solver.state();
    state.n0 = Some(1.0);
    let e = solver.restore(state).unwrap_err();
    assert!(matches!(e, StateError::Solver { .. }), "{e}");
    assert!(e.to_string().contains("ISPH"), "{e}");
}
