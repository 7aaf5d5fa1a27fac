//! # C13 — the open forms (4.5)–(4.7) equal the tensor form Ab
//!
//! Source: thesis §4.2, eqs. (4.5)–(4.7) (the component form of the default model Ab for
//! incompressible 2D flow); physics.md §3.4.
//!
//! Goal: the tensor implementation `T = μA + Ψ1 Å + Ψ2 A·A` (upper-convected Å, module
//! `fluid`) equals the thesis's component formulas for arbitrary velocity gradients and
//! rates.
//!
//! Setup: 20 000 random traceless velocity gradients L (incompressible, as (4.6) assumes) with
//! entries in [−1, 1]·10^k, random rates D L/Dt, random μ, Ψ1 (both signs) and Ψ2 = ratio·Ψ1; a
//! fixed pseudo-random stream, so every run sees the same cases. `D A/Dt = D L/Dt + (D L/Dt)ᵀ`.
//!
//! Parameters: scale exponents k ∈ {−2, 0, 2, 3}; μ ∈ [0.1, 20] Pa s; |Ψ1| ∈ [1e-4, 1e-2] Pa s².
//!
//! Acceptance: max |T_open − T_tensor| / max|T| ≤ 1e-12 (acceptance bound): both are the same
//! polynomial, evaluated in different orders, so only rounding (~1e-15 relative) differs.

use crate::harness::Measurement;
use nalgebra::Matrix2;
use swellsph::fluid::{open_form_ab, ConstitutiveLaw, Form, SecondOrderFluid};
use swellsph::lattice::SplitMix64;
use swellsph::register::Status;

pub fn check() -> Measurement {
    let mut rng = SplitMix64::new(13);
    let mut u = move |a: f64, b: f64| a + (b - a) * rng.next_f64();
    let mut worst: f64 = 0.0;
    for case in 0..20_000 {
        let scale = [1e-2, 1.0, 1e2, 1e3][case % 4];
        let (lxx, lxy, lyx) = (
            u(-1.0, 1.0) * scale,
            u(-1.0, 1.0) * scale,
            u(-1.0, 1.0) * scale,
        );
        let l = Matrix2::new(lxx, lxy, lyx, -lxx);
        let dl =
            Matrix2::new(u(-1.0, 1.0), u(-1.0, 1.0), u(-1.0, 1.0), u(-1.0, 1.0)) * scale * scale;
        let mu = u(0.1, 20.0);
        let psi1 = u(1e-4, 1e-2) * if case % 2 == 0 { -1.0 } else { 1.0 };
        let psi2 = u(-0.5, 0.5) * psi1;
        let law = SecondOrderFluid {
            mu,
            psi1,
            psi2,
            form: Form::Ab,
        };
        let tensor = law.extra_stress(&l, &(dl + dl.transpose()));
        let open = open_form_ab(mu, psi1, psi2, &l, &dl);
        let e = (tensor - open).abs().max() / tensor.abs().max().max(open.abs().max());
        worst = worst.max(e);
    }
    let mut m = Measurement::at_most(worst, 1e-12, Status::Reproduced);
    m.detail(format!(
        "20000 random cases: worst relative difference {worst:.2e}"
    ));
    m
}
