//! # C4 — divergence, product-rule form
//!
//! Source: thesis §3.2, eq. (3.18); physics.md §2.2.
//!
//! Goal: the product-rule divergence
//! `(1/ρ_i)(∇·f)_i = Σ_j m_j (f_i/ρ_i² + f_j/ρ_j²)·∇_i W_ij` reproduces the divergence of linear
//! vector fields and of linear tensor fields (the stress divergence of thesis Case 3).
//!
//! Setup: interior particle of a regular lattice off its origin, quintic kernel, uniform density
//! ρ = 1000 kg/m³ (so a slip in the ρ factors shows), mass ρ dx dy. Vector field `f = f0 + G x`
//! with `∇·f = tr G`; tensor field `T(x) = T0 + x_1 A + x_2 B` with `(∇·T)_k = A_k1 + B_k2`.
//!
//! Parameters: h = 1.6·max(dx, dy) on the square lattice and the three thesis arrays; `G = [[1.5,
//! −0.7], [2.2, 0.4]]`, `f0 = (4, −3)`, `A = [[2, 1], [0.5, −1]]`, `B = [[−0.3, 3], [1, 0.7]]`,
//! `T0 = [[10, 2], [2, −5]]`.
//!
//! Acceptance: relative error ≤ 1e-3. Why: on a symmetric lattice `Σ_j V_j ∇W_ij = 0` exactly, so
//! the product form reduces to the difference form of C3 and inherits its lattice error (~5e-4);
//! the constant parts `f0`, `T0` must drop out to rounding.

use crate::common::{rel_err_vec, ARRAYS};
use crate::harness::Measurement;
use nalgebra::{Matrix2, Vector2};
use swellsph::kernel::QuinticSpline;
use swellsph::lattice::{interior_probe, ParticleBlock};
use swellsph::operators::div_over_rho_at;
use swellsph::register::Status;

pub fn check() -> Measurement {
    let mut m = Measurement::at_most(0.0, 1e-3, Status::Reproduced);
    let rho = 1000.0;
    let g = Matrix2::new(1.5, -0.7, 2.2, 0.4);
    let f0 = Vector2::new(4.0, -3.0);
    let a_t = Matrix2::new(2.0, 1.0, 0.5, -1.0);
    let b_t = Matrix2::new(-0.3, 3.0, 1.0, 0.7);
    let t0 = Matrix2::new(10.0, 2.0, 2.0, -5.0);
    let div_t = Vector2::new(a_t[(0, 0)] + b_t[(0, 1)], a_t[(1, 0)] + b_t[(1, 1)]);
    let mut worst: f64 = 0.0;
    for a in ARRAYS {
        let (probe, i) = interior_probe(QuinticSpline, a.dx, a.dy, a.h(1.6), a.centre());
        let block = ParticleBlock::new(
            QuinticSpline,
            probe.h,
            probe.domain,
            probe.x,
            a.dx * a.dy,
            rho,
        )
        .expect("lattice");
        let ctx = block.ctx();
        let f = block.sample(|x| f0 + g * x);
        let ev = (div_over_rho_at(&ctx, i, &f) * rho - g.trace()).abs() / g.trace().abs();
        let t = block.sample(|x| t0 + a_t * x.x + b_t * x.y);
        let et = rel_err_vec(div_over_rho_at(&ctx, i, &t) * rho, div_t);
        m.detail(format!("{:<28} vector {ev:.3e}  tensor {et:.3e}", a.name));
        worst = worst.max(ev).max(et);
    }
    m.value = worst;
    m
}
