//! # C1 — kernel normalisation
//!
//! Source: thesis §3.1, eqs. (3.3) (cubic spline) and (3.4) (quintic spline); physics.md §1.1–1.2.
//! The Wendland C2 constants are from Dehnen & Aly (2012).
//!
//! Goal: show that the normalisation constants in `swellsph::kernel` make `∫ W dV = 1`: the
//! quintic's 2D constant 7/(478π h²) quoted by the thesis, the cubic's 1/h, 15/(7π h²), 3/(2π h³),
//! and our 3D quintic constant 1/(120π h³) — not the often-copied 3/(359π h³).
//!
//! Setup: (i) radial integral `σ_d ∫ q(s) ω_d s^{d−1} ds` (ω = 2, 2π, 4π) by 8-point
//! Gauss–Legendre on each unit interval of the support: exact for these piecewise polynomials up
//! to rounding. (ii) An independent 2D check: the midpoint sum of `W(|x|, h)` over a Cartesian grid
//! of spacing h/200, which does not rely on the polynomial structure. (iii) Negative control: the
//! copied 3D quintic constant must be visibly off.
//!
//! Parameters: h = 1 (the constants scale exactly with h^d); kernels quintic, cubic, Wendland C2;
//! d = 1, 2, 3; grid spacing h/200.
//!
//! Acceptance: max |∫W − 1| ≤ 1e-8 over all kernels, dimensions and both quadratures. Why 1e-8:
//! the acceptance bound for the numerical quadrature; the exact rule lands at rounding level (~1e-15),
//! the grid sum of a C²–C⁴ kernel at spacing h/200 far below 1e-8. The copied constant must give
//! an error above 1e-3 (it is 0.28 % off).

use crate::common::integrate_piecewise;
use crate::harness::Measurement;
use std::f64::consts::PI;
use swellsph::kernel::{grid_integral_2d, CubicSpline, Dim, Kernel, QuinticSpline, WendlandC2};
use swellsph::register::Status;

fn radial_integral<K: Kernel>(k: K, dim: Dim) -> f64 {
    let kappa = k.support() as i32;
    let (omega, p) = match dim {
        Dim::One => (2.0, 0),
        Dim::Two => (2.0 * PI, 1),
        Dim::Three => (4.0 * PI, 2),
    };
    k.sigma(dim) * integrate_piecewise(0, kappa, |s| k.shape(s) * omega * s.powi(p))
}

fn errors<K: Kernel>(k: K, m: &mut Measurement) -> f64 {
    let mut worst: f64 = 0.0;
    for dim in [Dim::One, Dim::Two, Dim::Three] {
        let e = (radial_integral(k, dim) - 1.0).abs();
        m.detail(format!(
            "{:<12} {}D exact-rule |∫W − 1| = {e:.2e}",
            K::NAME,
            dim.d()
        ));
        worst = worst.max(e);
    }
    let g = (grid_integral_2d(k, 1.0, 200) - 1.0).abs();
    m.detail(format!("{:<12} 2D grid-sum  |∫W − 1| = {g:.2e}", K::NAME));
    worst.max(g)
}

pub fn check() -> Measurement {
    let mut m = Measurement::at_most(0.0, 1e-8, Status::Reproduced);
    let worst = errors(QuinticSpline, &mut m)
        .max(errors(CubicSpline, &mut m))
        .max(errors(WendlandC2, &mut m));
    m.value = worst;
    // The quoted constants are literally those in the code: check them by value too.
    m.require(
        QuinticSpline.sigma(Dim::Two) == 7.0 / (478.0 * PI),
        "quintic σ2 = 7/(478π)",
    );
    m.require(
        CubicSpline.sigma(Dim::One) == 1.0
            && CubicSpline.sigma(Dim::Two) == 15.0 / (7.0 * PI)
            && CubicSpline.sigma(Dim::Three) == 3.0 / (2.0 * PI),
        "cubic σ1, σ2, σ3 = 1, 15/(7π), 3/(2π)",
    );
    let copied = 3.0 / (359.0 * PI);
    let off =
        copied / QuinticSpline.sigma(Dim::Three) * radial_integral(QuinticSpline, Dim::Three) - 1.0;
    m.require(
        off > 1e-3,
        format!("copied 3D quintic constant 3/(359π) gives ∫W − 1 = {off:.4e} (> 1e-3)"),
    );
    m
}
