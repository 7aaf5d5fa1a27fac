//! # C3 — gradient, difference form
//!
//! Source: thesis §3.2, eqs. (3.16)/(3.17); physics.md §2.1.
//!
//! Goal: the difference-form gradient `(∇f)_i = Σ_j V_j (f_j − f_i) ⊗ ∇_i W_ij` reproduces the
//! gradient of linear scalar and vector fields (the velocity gradient `L_ab = ∂v_a/∂x_b`) at an
//! interior particle.
//!
//! Setup: a particle inside a regular lattice that covers its whole support, placed off the
//! lattice origin; neighbours from the cell list; quintic kernel (thesis default). Fields
//! `f = 3 + 2x − 5y` and `v = G x` with `G = [[1.5, −0.7], [2.2, −1.5]]`.
//!
//! Parameters: h = 1.6·max(dx, dy) on the square lattice and on the thesis's anisotropic arrays
//! (die 1e-3 × 4e-4 m, channel 300×33, Poiseuille 30×70).
//!
//! Acceptance: relative error ≤ 1e-3 (acceptance bound). Why it is not zero: the operator is exact only
//! where the lattice sum `Σ V_j x_ji ⊗ ∇W_ij` equals the identity; on a regular lattice it misses
//! by a lattice (aliasing) error, predicted 5.3e-4 at h = 1.6 dx on the square lattice
//! (physics.md §2.1: grad(x) = 0.99947).

use crate::common::{rel_err_vec, ARRAYS};
use crate::harness::Measurement;
use nalgebra::{Matrix2, Vector2};
use swellsph::kernel::QuinticSpline;
use swellsph::lattice::interior_probe;
use swellsph::operators::gradient_at;
use swellsph::register::Status;

pub fn check() -> Measurement {
    let mut m = Measurement::at_most(0.0, 1e-3, Status::Reproduced);
    let g = Matrix2::new(1.5, -0.7, 2.2, -1.5);
    let mut worst: f64 = 0.0;
    for a in ARRAYS {
        let (block, i) = interior_probe(QuinticSpline, a.dx, a.dy, a.h(1.6), a.centre());
        let ctx = block.ctx();
        let f = block.sample(|x| 3.0 + 2.0 * x.x - 5.0 * x.y);
        let es = rel_err_vec(gradient_at(&ctx, i, &f), Vector2::new(2.0, -5.0));
        let v = block.sample(|x| g * x);
        let l = gradient_at(&ctx, i, &v);
        let ev = (l - g).norm() / g.norm();
        m.detail(format!(
            "{:<28} scalar {es:.3e}  velocity gradient {ev:.3e}  ({} neighbours)",
            a.name,
            ctx.neighbours.of(i).len()
        ));
        worst = worst.max(es).max(ev);
    }
    m.value = worst;
    m
}
