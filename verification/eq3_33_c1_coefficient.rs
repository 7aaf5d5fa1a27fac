//! # C6a–C6c — the coefficient c1 of the second-derivative operator
//!
//! Source: thesis §3.4, eqs. (3.28)–(3.35), and the sentence after (3.33): "the value of
//! coefficient c1 as 1/24 and 1/15 for two and three dimensions"; physics.md §2.5.
//!
//! Goal: establish what c1 is and where the thesis's 1/24 comes from.
//! (a) c1, defined by `∫ W e_l e_k e_s e_m dV = c1 (δ_lk δ_sm + δ_ls δ_km + δ_lm δ_ks)`, is the
//!     kernel moment `∫ W e_x² e_y² dV`: 1/8 in 2D and 1/15 in 3D (with `c = ∫ W e_x² dV = 1/d`).
//!     The thesis's 2D value 1/24 is therefore refuted; its 3D value 1/15 holds.
//! (b) 1/24 is exactly what the contraction `c1 = (c − 1/(d+2))/2` gives when the 3D second-rank
//!     coefficient c = 1/3 (the thesis computes c "by taking the trace", a 3D result) is put into the
//!     2D formula (d + 2 = 4).
//! (c) The operator depends only on `c − 2c1`, which the contraction pins to `1/(d+2)`: the thesis
//!     pair (1/3, 1/24) gives the coefficient `1/(c − 2c1) = 4`, the correct 2D value, so the
//!     thesis's final operator is right even though its c1 is not.
//!
//! Setup: the moments by product quadrature — Gauss–Legendre in r on each unit interval of the
//! support, Gauss–Legendre in cos θ (3D) and the trapezoid rule in the azimuth (64 points) — which
//! is exact up to rounding for these polynomial × trigonometric integrands. Kernels quintic and
//! cubic (the moments do not depend on the kernel). For (c) also the operator itself on a lattice.
//!
//! Parameters: h = 1; lattice for (c): square, h = 1.6 dx, field x² + 3xy − y².
//!
//! Acceptance: each metric ≤ 1e-10: the quadratures are exact, so only rounding (~1e-15 on sums
//! of O(1) terms) remains; 1e-10 leaves margin without admitting any real discrepancy (the thesis
//! value is 0.083 away). Refutation of (a) additionally requires |c1 − 1/24| > 0.05.

use crate::common::{gauss_legendre_8, integrate_piecewise, SQUARE};
use crate::harness::Measurement;
use std::f64::consts::TAU;
use swellsph::kernel::{CubicSpline, Dim, Kernel, QuinticSpline};
use swellsph::lattice::interior_probe;
use swellsph::operators::{second_derivative_at, second_derivative_with_coefficient_at};
use swellsph::register::Status;

/// Kernel-weighted angular moment `∫ W g(e) dV` for a direction function `g`, in 2D or 3D.
fn moment<K: Kernel>(k: K, dim: Dim, g: impl Fn(f64, f64, f64) -> f64) -> f64 {
    const NPHI: usize = 64;
    let kappa = k.support() as i32;
    match dim {
        Dim::Two => {
            let radial = integrate_piecewise(0, kappa, |s| k.sigma(Dim::Two) * k.shape(s) * s);
            let ang: f64 = (0..NPHI)
                .map(|t| {
                    let phi = TAU * t as f64 / NPHI as f64;
                    g(phi.cos(), phi.sin(), 0.0)
                })
                .sum::<f64>()
                * (TAU / NPHI as f64);
            radial * ang
        }
        Dim::Three => {
            let radial =
                integrate_piecewise(0, kappa, |s| k.sigma(Dim::Three) * k.shape(s) * s * s);
            let mut ang = 0.0;
            for (u, wu) in gauss_legendre_8() {
                let st = (1.0 - u * u).sqrt();
                for t in 0..NPHI {
                    let phi = TAU * t as f64 / NPHI as f64;
                    ang += wu * (TAU / NPHI as f64) * g(st * phi.cos(), st * phi.sin(), u);
                }
            }
            radial * ang
        }
        Dim::One => unreachable!("the moments are for 2D and 3D"),
    }
}

/// (c, c1, ⟨e_x⁴⟩) for a kernel and dimension.
fn moments<K: Kernel>(k: K, dim: Dim) -> (f64, f64, f64) {
    (
        moment(k, dim, |x, _, _| x * x),
        moment(k, dim, |x, y, _| x * x * y * y),
        moment(k, dim, |x, _, _| x.powi(4)),
    )
}

pub fn check_a() -> Measurement {
    let mut m = Measurement::at_most(0.0, 1e-10, Status::Refuted);
    let mut worst: f64 = 0.0;
    for (name, (c2, c1_2, q2), (c3, c1_3, q3)) in [
        (
            "quintic",
            moments(QuinticSpline, Dim::Two),
            moments(QuinticSpline, Dim::Three),
        ),
        (
            "cubic",
            moments(CubicSpline, Dim::Two),
            moments(CubicSpline, Dim::Three),
        ),
    ] {
        m.detail(format!(
            "{name:<8} 2D: c = {c2:.15}, c1 = {c1_2:.15}, <ex^4> = {q2:.15};  3D: c = {c3:.15}, c1 = {c1_3:.15}"
        ));
        worst = worst
            .max((c1_2 - 1.0 / 8.0).abs())
            .max((c1_3 - 1.0 / 15.0).abs())
            .max((c2 - 0.5).abs())
            .max((c3 - 1.0 / 3.0).abs())
            .max((q2 - 3.0 * c1_2).abs())
            .max((q3 - 3.0 * c1_3).abs());
    }
    m.value = worst;
    let (_, c1_2, _) = moments(QuinticSpline, Dim::Two);
    let (_, c1_3, _) = moments(QuinticSpline, Dim::Three);
    m.require(
        (c1_2 - 1.0 / 24.0).abs() > 0.05,
        format!(
            "thesis 2D value 1/24 refuted: c1 = {c1_2:.6} = 1/8, off by {:.4}",
            c1_2 - 1.0 / 24.0
        ),
    );
    m.require(
        (c1_3 - 1.0 / 15.0).abs() < 1e-10,
        "thesis 3D value 1/15 holds",
    );
    m
}

pub fn check_b() -> Measurement {
    let mut m = Measurement::at_most(0.0, 1e-10, Status::Reproduced);
    let (c3, _, _) = moments(QuinticSpline, Dim::Three);
    let (c2, c1_2, _) = moments(QuinticSpline, Dim::Two);
    let thesis = (c3 - 1.0 / 4.0) / 2.0; // 3D c in the 2D contraction (d + 2 = 4)
    let consistent = (c2 - 1.0 / 4.0) / 2.0; // 2D c in the 2D contraction
    m.value = (thesis - 1.0 / 24.0).abs();
    m.detail(format!(
        "(c_3D − 1/4)/2 = {thesis:.15} vs 1/24 = {:.15}",
        1.0 / 24.0
    ));
    m.require(
        (consistent - c1_2).abs() < 1e-10,
        format!(
            "with the 2D c the contraction gives {consistent:.15} = the 2D moment c1 {c1_2:.15}"
        ),
    );
    m
}

pub fn check_c() -> Measurement {
    let mut m = Measurement::at_most(0.0, 1e-10, Status::Reproduced);
    let (c3, _, _) = moments(QuinticSpline, Dim::Three);
    let (c2, c1_2, _) = moments(QuinticSpline, Dim::Two);
    let a_thesis = 1.0 / (c3 - 2.0 / 24.0);
    let a_true = 1.0 / (c2 - 2.0 * c1_2);
    m.detail(format!("1/(c − 2c1): thesis pair (1/3, 1/24) → {a_thesis:.15}; true 2D pair (1/2, 1/8) → {a_true:.15}"));
    let (block, i) = interior_probe(
        QuinticSpline,
        SQUARE.dx,
        SQUARE.dy,
        SQUARE.h(1.6),
        SQUARE.centre(),
    );
    let ctx = block.ctx();
    let f = block.sample(|x| x.x * x.x + 3.0 * x.x * x.y - x.y * x.y);
    let h_thesis = second_derivative_with_coefficient_at(&ctx, i, &f, a_thesis);
    let h_ours = second_derivative_at(&ctx, i, &f);
    let diff = (h_thesis - h_ours).abs().max();
    m.detail(format!(
        "lattice Hessian, thesis coefficient vs a = 4: max difference {diff:.2e}"
    ));
    m.value = (a_thesis - 4.0).abs().max((a_true - 4.0).abs()).max(diff);
    m
}
