//! Soak test (issue #8, part 5d): the thesis's Newtonian Poiseuille channel (30 × 70 fluid
//! particles, quintic, WSPH, h = 1.6 dx) for 100 000 steps: t = 8.9 s, 88 start-up times
//! H²/(π²ν) = 0.10 s.
//!
//! Checked over the whole run, at every 1000th step: the fluid mass (fixed particle masses, no
//! inflow or outflow: the sum must stay the same to the last bit), the largest density deviation
//! |ρ − ρ0|/ρ0 of a fluid particle, the fluid's x-momentum against the steady Poiseuille value
//! M (2/3) v_max, and its y-momentum (zero by the channel's symmetry).
//!
//! Acceptance: mass to the bit (nothing creates or removes fluid); density deviation below
//! 1 % (the WSPH design value of the sound speed, c = 10 v_ref, gives ~ (v/c)² = 1 % at most);
//! over the second half of the run (steady), |P_x/P_steady − 1| ≤ 1 % (the C10 profile bound,
//! integrated) and its drift between the first and last sample of that half ≤ 0.1 % (no secular
//! drift: a steady flow holds its momentum; 10× below the profile bound); |P_y| ≤ 1e-6 P_x
//! (symmetry up to rounding accumulated over 1e5 steps; measured values are recorded in
//! `verification/STUDIES.md`). Slow (about 6 minutes on 2 cores):
//! `cargo test --release --test soak -- --ignored`.

use swellsph::constitutive::Newtonian;
use swellsph::kernel::QuinticSpline;
use swellsph::particles::Kind;
use swellsph::run::scene_solver;
use swellsph::scene::Scene;

#[test]
#[ignore = "slow: 1e5 steps, about 6 minutes on 2 cores"]
fn the_newtonian_channel_holds_mass_momentum_and_density_for_1e5_steps() {
    let scene = Scene::load("poiseuille-newtonian", &[]).unwrap();
    let d = scene.derived();
    let mut s = scene_solver(
        &scene,
        QuinticSpline,
        Newtonian {
            mu: scene.fluid.viscosity,
        },
    );
    let fluid: Vec<usize> = (0..s.particles.len())
        .filter(|&i| s.particles.kind[i] == Kind::Fluid)
        .collect();
    let mass = |s: &swellsph::solver::Sph<_, _, _>| -> f64 {
        fluid.iter().map(|&i| s.particles.mass[i]).sum()
    };
    let m0 = mass(&s);
    let (rho0, h_w) = (scene.fluid.density, scene.geometry.width);
    let v_max = rho0 * scene.forcing.body_force * h_w * h_w / (8.0 * scene.fluid.viscosity);
    let p_steady = m0 * 2.0 / 3.0 * v_max;
    let steps = 100_000;
    let (mut max_dev, mut worst_px, mut worst_py) = (0.0f64, 0.0f64, 0.0f64);
    let mut half = Vec::new();
    for k in 1..=steps {
        s.step(d.dt).unwrap_or_else(|e| panic!("step {k}: {e}"));
        if k % 1000 == 0 {
            let p = &s.particles;
            let (mut px, mut py) = (0.0, 0.0);
            for &i in &fluid {
                px += p.mass[i] * p.v[i].x;
                py += p.mass[i] * p.v[i].y;
                max_dev = max_dev.max((p.rho[i] - rho0).abs() / rho0);
            }
            assert_eq!(mass(&s).to_bits(), m0.to_bits(), "fluid mass at step {k}");
            if k > steps / 2 {
                worst_px = worst_px.max((px / p_steady - 1.0).abs());
                worst_py = worst_py.max((py / px).abs());
                half.push(px);
            }
        }
    }
    let drift = (half.last().unwrap() / half.first().unwrap() - 1.0).abs();
    println!(
        "soak: {steps} steps to t = {:.4} s; max density deviation {max_dev:.3e}; \
         steady half: max |Px/P_steady − 1| = {worst_px:.3e}, drift {drift:.3e}, max |Py/Px| = {worst_py:.3e}",
        s.time
    );
    assert!(max_dev < 0.01, "density deviation {max_dev}");
    assert!(
        worst_px <= 0.01,
        "x-momentum off the steady value by {worst_px}"
    );
    assert!(drift <= 1e-3, "x-momentum drift {drift}");
    assert!(worst_py <= 1e-6, "y-momentum {worst_py} of the x-momentum");
}
