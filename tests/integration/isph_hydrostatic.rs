//! ISPH keeps a fluid at rest under gravity at rest: the projection's wall condition
//! ∂p/∂n = ρ v*·n/Δt removes the predicted wall-normal velocity once, and the pressure is
//! hydrostatic. (The PPE-level version of the same state, a single solve, is in `ppe.rs`.)

use nalgebra::Vector2;
use swellsph::fluid::Newtonian;
use swellsph::particles::Kind;
use swellsph::ppe::Bicgstab;
use swellsph::scene::WallVelocity;
use swellsph::solver::Projection;

use crate::common;

const G: f64 = 10.0;
const RHO0: f64 = 1000.0;
const DT: f64 = 1e-4;

#[test]
fn a_fluid_at_rest_under_gravity_stays_at_rest() {
    let params = common::channel_params(0.0, Vector2::new(0.0, -G), 3, WallVelocity::Extrapolate);
    // A closed channel 20 × 10 particles (1 mm spacing), periodic in x, walls below and above.
    let pressure = Box::new(Bicgstab {
        tolerance: 1e-10,
        max_iterations: 1000,
    });
    let mut s = common::closed_channel(Newtonian { mu: 1.0 }, params)
        .with_projection(Projection::new(pressure, 0.0));
    let y0: Vec<f64> = s.particles.x.iter().map(|x| x.y).collect();
    // 100 steps (viscous bound 0.125 h²/ν = 3.2e-4 s > Δt).
    for _ in 0..100 {
        s.step(DT).expect("stable");
    }
    let p = &s.particles;
    let fluid: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).collect();
    let v_max = fluid.iter().map(|&i| p.v[i].norm()).fold(0.0, f64::max);
    let dy_max = fluid
        .iter()
        .map(|&i| (p.x[i].y - y0[i]).abs())
        .fold(0.0, f64::max);
    // Least-squares slope of p against y over the fluid.
    let n = fluid.len() as f64;
    let (sy, sp, syy, syp) = fluid.iter().fold((0.0, 0.0, 0.0, 0.0), |a, &i| {
        let (y, q) = (p.x[i].y, p.p[i]);
        (a.0 + y, a.1 + q, a.2 + y * y, a.3 + y * q)
    });
    let slope = (n * syp - sy * sp) / (n * syy - sy * sy);
    // Bounds from the gradient (3.16)'s lattice error, ~5e-4 at h = 1.6 dx (operators.rs): the
    // correction misses g Δt by that fraction each step, so the velocity stays below 2e-3 g Δt
    // (4× margin; measured 6e-7 m/s = 6e-4 g Δt) and the pressure gradient is hydrostatic to
    // 2e-3 (measured 5.3e-4). A wall condition that removes the normal push twice, or misses a
    // normal velocity, leaves ~g Δt (measured 0.96 g Δt with the earlier form).
    assert!(
        v_max < 2e-3 * G * DT,
        "max |v| = {v_max:e} m/s against g Δt = {:e}",
        G * DT
    );
    assert!(
        dy_max < 2e-3 * G * DT * 100.0 * DT,
        "rows moved by {dy_max:e} m"
    );
    assert!(
        (slope / (-RHO0 * G) - 1.0).abs() < 2e-3,
        "dp/dy = {slope} against the hydrostatic {}",
        -RHO0 * G
    );
}
