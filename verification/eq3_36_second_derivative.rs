//! # C6d–C6e — the full second derivative, accuracy and negative controls
//!
//! Source: thesis §3.4, eq. (3.36) (after Yildiz, Rook & Suleman 2009); physics.md §2.5.
//!
//! Goal: (d) the 2D operator `H_i = Σ_j V_j (f_i − f_j) [4 e_s e_m − δ_sm] F_ij` reproduces the
//! Hessians of x², xy and y² at an interior particle, with a lattice error that falls like
//! (dx/h)⁴; (e) the two wrong coefficients — the 3D value 5 used in 2D, and c = 1/2 mixed with the
//! thesis's c1 = 1/24, i.e. `1/(c − 2c1) = 12/5` — give visibly wrong Hessians.
//!
//! Setup: interior particle of a regular lattice, off the lattice origin (so `f_i − f_j` has linear
//! parts), neighbours from the cell list, quintic kernel. Error of a field: the largest component
//! error of the 2×2 Hessian divided by its largest exact component (2 for x², y²; 1 for xy).
//!
//! Parameters: square lattice at h/dx = 1.6, 2.0, 2.5, 3.0; the thesis arrays (die, channel,
//! Poiseuille) at h = 1.6·max(dx, dy).
//!
//! Acceptance: (d) error ≤ 3 % at h = 1.6·max spacing on every array (physics.md predicts 2.55 %
//! from the xy component on the square lattice) and ≤ 1.1 % at h = 2 dx (predicted 1.07 %); the
//! observed order of the lattice error between h = 2dx and 3dx within [3.5, 4.5] (theory: the
//! anisotropy of the lattice 4th moment decays like (dx/h)⁴). (e): both wrong coefficients give
//! an error ≥ 10 %, far above the 3 % of the right one (physics.md: 2.78 and 0.81 for ∂²x²/∂x²).

use crate::common::{Array, ARRAYS, SQUARE};
use crate::harness::Measurement;
use nalgebra::Matrix2;
use swellsph::kernel::QuinticSpline;
use swellsph::register::Status;

/// Worst relative Hessian error over x², xy, y², and the x² Hessian, with coefficient `coeff`
/// at h = h_factor · max(dx, dy) on the array `a`.
fn hessian_error(a: &Array, h_factor: f64, coeff: f64) -> (f64, Matrix2<f64>) {
    let h = h_factor * a.dx.max(a.dy);
    swellsph::lattice::hessian_error(QuinticSpline, a.dx, a.dy, h, a.centre(), coeff)
}

pub fn check_d() -> Measurement {
    let mut m = Measurement::at_most(0.0, 0.03, Status::Reproduced);
    let mut worst: f64 = 0.0;
    for a in ARRAYS {
        let (e, h) = hessian_error(&a, 1.6, 4.0);
        m.detail(format!(
            "{:<28} h = 1.6·max: error {:.3e}; ∂²(x²) = ({:.4}, {:.4}, {:.4})",
            a.name,
            e,
            h[(0, 0)],
            h[(0, 1)],
            h[(1, 1)]
        ));
        worst = worst.max(e);
    }
    m.value = worst;
    let ratios = [1.6, 2.0, 2.5, 3.0];
    let errs: Vec<f64> = ratios
        .iter()
        .map(|&r| hessian_error(&SQUARE, r, 4.0).0)
        .collect();
    for (r, e) in ratios.iter().zip(&errs) {
        m.detail(format!("square h/dx = {r:.1}: error {e:.4e}"));
    }
    m.require(
        errs[1] <= 0.011,
        format!("error at h = 2 dx {:.4e} ≤ 1.1e-2", errs[1]),
    );
    let order = -(errs[3] / errs[1]).ln() / (3.0f64 / 2.0).ln();
    let order_25 = -(errs[2] / errs[1]).ln() / (2.5f64 / 2.0).ln();
    m.require(
        (3.5..=4.5).contains(&order),
        format!("observed order of the lattice error between h/dx = 2 and 3: {order:.3} (2→2.5: {order_25:.3}) in [3.5, 4.5]"),
    );
    m
}

pub fn check_e() -> Measurement {
    let mut m = Measurement::at_least(0.0, 0.10, Status::Reproduced);
    let (right, _) = hessian_error(&SQUARE, 1.6, 4.0);
    let (five, h5) = hessian_error(&SQUARE, 1.6, 5.0);
    let (mixed, hm) = hessian_error(&SQUARE, 1.6, 12.0 / 5.0);
    m.detail(format!("a = 4 (right): error {right:.3e}"));
    m.detail(format!(
        "a = 5 (3D value in 2D): error {five:.3e}; ∂²(x²)/∂x² = {:.4}, ∂²(x²)/∂y² = {:.4}",
        h5[(0, 0)],
        h5[(1, 1)]
    ));
    m.detail(format!(
        "a = 12/5 (c = 1/2 with c1 = 1/24): error {mixed:.3e}; ∂²(x²)/∂x² = {:.4}",
        hm[(0, 0)]
    ));
    m.value = five.min(mixed);
    m
}
