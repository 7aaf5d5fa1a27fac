//! The semi-implicit `DA/Dt` treatment in a whole run: a coarse second-order channel started
//! from rest reaches the same steady profile as with the lagged treatment (at steady state
//! `DA/Dt = 0`, so the treatment can change only the start-up), and its summary names the
//! Helmholtz pass. (Its stability bounds: claims C20a, C20b.)

use swellsph::run::Summary;

use crate::common;

fn channel(treatment: &str) -> Summary {
    // 20 × 9 particles over 0.02 m × 0.01 m, Ψ1 = −5e-4 Pa s² (below both bounds at this
    // spacing), to t = 0.01 s = 10 τ (τ = H²/(π²ν)): 5272 steps.
    let sets: Vec<String> = ["fluid.psi1=-5e-4"]
        .iter()
        .chain(&common::COARSE_CHANNEL)
        .map(|s| s.to_string())
        .chain([format!("solver.psi1_treatment={treatment}")])
        .collect();
    common::load_and_run(
        "channel-second-order-coarse",
        &sets,
        &format!("semi-implicit-{treatment}"),
    )
    .unwrap()
}

#[test]
fn the_semi_implicit_channel_reaches_the_lagged_steady_profile() {
    let (lagged, semi) = rayon::join(|| channel("lagged"), || channel("semi-implicit"));
    assert!(
        semi.pipeline.iter().any(|p| p == "helmholtz"),
        "{:?}",
        semi.pipeline
    );
    assert!(!lagged.pipeline.iter().any(|p| p == "helmholtz"));
    let (cl, cs) = (lagged.channel.unwrap(), semi.channel.unwrap());
    // The same discrete steady state: measured |v_s/v_l − 1| = 3e-6; 1e-4 leaves room for the
    // start-up remnant e^{−t/τ} = e^{−10} ≈ 5e-5, which the treatments shape differently.
    let rel = (cs.centerline_velocity / cl.centerline_velocity - 1.0).abs();
    assert!(rel <= 1e-4, "centreline velocities differ by {rel:e}");
    // Against the analytic steady profile: the lagged run's lattice error at this spacing is
    // 6.1e-4 (measured); the semi-implicit one must be as good (6.1e-4 measured), bound 1e-3.
    assert!(cl.profile_error <= 1e-3, "lagged {}", cl.profile_error);
    assert!(
        cs.profile_error <= 1e-3,
        "semi-implicit {}",
        cs.profile_error
    );
}
