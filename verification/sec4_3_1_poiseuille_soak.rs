//! # C10s — the Newtonian channel for 1e5 steps: mass, momentum and density hold
//!
//! Source: thesis §4.3.1 (the Newtonian Poiseuille set-up of claim C10), run for far longer
//! than the thesis did: a soak test of the WSPH solver.
//!
//! Goal: show that nothing accumulates over a long run: the fluid mass stays exact, the density
//! stays within its WSPH bound, and the steady flow holds its momentum without drift.
//!
//! Setup: `poiseuille-newtonian` (30 × 70 fluid particles, quintic, h = 1.6 dx, WSPH) for
//! 100 000 steps: t = 8.9 s, 88 start-up times H²/(π²ν) = 0.10 s. At every 1000th step: the fluid
//! mass, the largest density deviation |ρ − ρ0|/ρ0 of a fluid particle, the fluid's
//! x-momentum against the steady Poiseuille value M (2/3) v_max, and its y-momentum.
//!
//! Parameters: the scene's (ρ0 = 1000 kg/m³, ν = 1e-6 m²/s, F = 2e-4 N/kg, H = 1 mm).
//!
//! Acceptance: primary metric the x-momentum drift over the steady second half (first to last
//! sample), ≤ 0.1 % (a steady flow holds its momentum; 10× below the profile bound). Further:
//! mass to the bit at every sample (fixed particle masses, no inflow or outflow); density
//! deviation below 1 % (the WSPH design value c = 10 v_ref gives ~ (v/c)² = 1 % at most); over the
//! steady half |P_x/P_steady − 1| ≤ 1 % (the C10 profile bound, integrated) and |P_y| ≤ 1e-6 P_x
//! (symmetry up to the rounding of 1e5 steps). Slow (about 6 minutes on 2 cores):
//! `cargo test --release --test verification -- --ignored C10s`.

use crate::harness::Measurement;
use swellsph::fluid::Newtonian;
use swellsph::kernel::QuinticSpline;
use swellsph::particles::Kind;
use swellsph::register::Status;
use swellsph::run::scene_solver;
use swellsph::scene::Scene;

pub fn check() -> Measurement {
    let scene = Scene::load("poiseuille-newtonian", &[]).expect("a built-in scene");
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
    let mass = |s: &swellsph::solver::Sph<_, _>| -> f64 {
        fluid.iter().map(|&i| s.particles.mass[i]).sum()
    };
    let m0 = mass(&s);
    let (rho0, h_w) = (scene.fluid.density, scene.geometry.width);
    let v_max = rho0 * scene.forcing.body_force * h_w * h_w / (8.0 * scene.fluid.viscosity);
    let p_steady = m0 * 2.0 / 3.0 * v_max;
    let steps = 100_000;
    let (mut max_dev, mut worst_px, mut worst_py) = (0.0f64, 0.0f64, 0.0f64);
    let mut mass_exact = true;
    let mut half = Vec::new();
    let mut stopped = None;
    for k in 1..=steps {
        if let Err(e) = s.step(d.dt) {
            stopped = Some(format!("step {k}: {e}"));
            break;
        }
        if k % 1000 == 0 {
            let p = &s.particles;
            let (mut px, mut py) = (0.0, 0.0);
            for &i in &fluid {
                px += p.mass[i] * p.v[i].x;
                py += p.mass[i] * p.v[i].y;
                max_dev = max_dev.max((p.rho[i] - rho0).abs() / rho0);
            }
            mass_exact &= mass(&s).to_bits() == m0.to_bits();
            if k > steps / 2 {
                worst_px = worst_px.max((px / p_steady - 1.0).abs());
                worst_py = worst_py.max((py / px).abs());
                half.push(px);
            }
        }
    }
    let drift = match (half.first(), half.last()) {
        (Some(a), Some(b)) => (b / a - 1.0).abs(),
        _ => f64::NAN,
    };
    let mut m = Measurement::at_most(drift, 1e-3, Status::Reproduced);
    m.detail(format!(
        "{} steps to t = {:.4} s; max density deviation {max_dev:.3e}; steady half: max |Px/P_steady − 1| = {worst_px:.3e}, drift {drift:.3e}, max |Py/Px| = {worst_py:.3e}",
        s.steps, s.time
    ));
    m.require(
        stopped.is_none(),
        format!(
            "the run holds: {}",
            stopped.as_deref().unwrap_or("every step")
        ),
    );
    m.require(
        mass_exact,
        "the fluid mass is the same to the last bit at every sample",
    );
    m.require(max_dev < 0.01, "density deviation below 1 %");
    m.require(
        worst_px <= 0.01,
        "x-momentum within 1 % of the steady value over the steady half",
    );
    m.require(
        worst_py <= 1e-6,
        "y-momentum at most 1e-6 of the x-momentum",
    );
    m
}
