//! The two pressure solvers on real PPE matrices: systems assembled by ISPH runs of the die and
//! of the second-order channel, solved by BiCGSTAB and by sparse LU.

use swellsph::ppe::{Bicgstab, PpeSystem, PressureSolver, SparseLu};
use swellsph::run::sample_ppe;
use swellsph::scene::Scene;

/// The PPE of step `steps` of an ISPH run of `scene` (Newtonian).
fn system_after(scene: &str, sets: &[&str], steps: usize) -> PpeSystem {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scene = Scene::load(scene, &sets).unwrap();
    sample_ppe(&scene, steps).unwrap()
}

/// BiCGSTAB at relative tolerance 1e-10 (no volume floor) and the direct solve agree to
/// ‖Δp‖/‖p‖ < 1e-6: the iterate's error is at most κ(A) times its residual, and κ of these
/// Jacobi-scaled matrices is below 1e4 (measured iteration counts of 100–200 suggest κ ~ 1e4).
fn agree(sys: &PpeSystem) -> f64 {
    let mut p_lu = vec![0.0; sys.a.n];
    let lu = SparseLu::default().solve(sys, &mut p_lu).unwrap();
    assert!(lu.residual < 1e-10, "LU residual {:e}", lu.residual);
    let mut sys = sys.clone();
    sys.abs_tolerance = 0.0;
    let mut p_it = vec![0.0; sys.a.n];
    let it = Bicgstab {
        tolerance: 1e-10,
        max_iterations: 5000,
    }
    .solve(&sys, &mut p_it)
    .unwrap();
    let diff: f64 = p_lu.iter().zip(&p_it).map(|(a, b)| (a - b) * (a - b)).sum();
    let norm: f64 = p_lu.iter().map(|a| a * a).sum();
    let rel = (diff / norm).sqrt();
    assert!(
        rel < 1e-6,
        "relative difference {rel:e} ({} iterations, residual {:e})",
        it.iterations,
        it.residual
    );
    rel
}

#[test]
fn bicgstab_and_lu_agree_on_the_die_ppe() {
    let sys = system_after("die-swell", &["fluid.psi1=0"], 20);
    assert!(sys.info.dirichlet > 0 && sys.info.pinned.is_none());
    agree(&sys);
}

#[test]
fn bicgstab_and_lu_agree_on_the_closed_channel_ppe() {
    let sys = system_after("channel-second-order-coarse", &[], 20);
    assert!(sys.info.pinned.is_some());
    agree(&sys);
}
