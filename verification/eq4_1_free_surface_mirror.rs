//! # C8 — zero-pressure mirror for the free-surface pressure gradient
//!
//! Source: thesis §4.2, eq. (4.1); physics.md §5.3.
//!
//! Goal: at a free-surface particle (p_i = 0), the mirrored form
//! `(∇p)_i = 2 Σ_j V_j p_j ∇_i W_ij` is exact for a linear pressure vanishing at the surface,
//! whereas the plain difference form (3.17) on the truncated support gives about half of it.
//!
//! Setup: a half lattice whose top row y = 0 is the free surface; the particle on that row in the
//! middle of a wide strip; hydrostatic-like pressure `p = −G y` (zero on the surface, G = 1 Pa/m);
//! quintic kernel; neighbours from the cell list.
//!
//! Parameters: square lattice (dx = 1) and the die array (1e-3 × 4e-4 m), h = 1.6·max(dx, dy); the
//! strip reaches two spare spacings beyond the support in x and downwards.
//!
//! Acceptance: mirror form |∂p/∂y / (−G) − 1| ≤ 1e-3, the lattice first-moment error of the
//! gradient (C3, ~5e-4); x component zero to rounding by symmetry (≤ 1e-9 G); the plain form's
//! ratio within [0.45, 0.55] (it "gives half": physics.md measures 0.4997).

use crate::common::{Array, DIE, SQUARE};
use crate::harness::Measurement;
use nalgebra::Vector2;
use swellsph::kernel::{Kernel, QuinticSpline};
use swellsph::lattice::{rectangular, ParticleBlock};
use swellsph::neighbours::Domain;
use swellsph::operators::{gradient_at, mirror_pressure_gradient_at};
use swellsph::register::Status;

/// (mirror ∂p/∂y, plain ∂p/∂y, mirror ∂p/∂x) at the surface probe, for G = 1.
fn surface_gradients(a: &Array) -> (f64, f64, f64) {
    let h = a.h(1.6);
    let reach = QuinticSpline.support() * h;
    let na = (reach / a.dx).ceil() as i64 + 2;
    let nb = (reach / a.dy).ceil() as i64 + 2;
    let x = rectangular(-na..=na, -nb..=0, a.dx, a.dy, Vector2::zeros());
    let probe = x
        .iter()
        .position(|p| p.x == 0.0 && p.y == 0.0)
        .expect("probe on the lattice");
    let block = ParticleBlock::new(QuinticSpline, h, Domain::open(), x, a.dx * a.dy, 1000.0)
        .expect("lattice");
    let p = block.sample(|x| -x.y);
    let ctx = block.ctx();
    let mirror = mirror_pressure_gradient_at(&ctx, probe, &p);
    let plain = gradient_at(&ctx, probe, &p);
    (mirror.y, plain.y, mirror.x)
}

pub fn check() -> Measurement {
    let mut m = Measurement::at_most(0.0, 1e-3, Status::Reproduced);
    let mut worst: f64 = 0.0;
    for a in [SQUARE, DIE] {
        let (mirror, plain, mx) = surface_gradients(&a);
        let e = (mirror / -1.0 - 1.0).abs();
        worst = worst.max(e);
        m.detail(format!(
            "{:<28} exact −1; mirror (4.1) {mirror:.5}; plain (3.17) {plain:.5}",
            a.name
        ));
        m.require(
            mx.abs() <= 1e-9,
            format!("{}: mirror x component {mx:.1e} vanishes", a.name),
        );
        m.require(
            (0.45..=0.55).contains(&(plain / -1.0)),
            format!(
                "{}: plain form gives {:.4} of the gradient (about half)",
                a.name,
                plain / -1.0
            ),
        );
    }
    m.value = worst;
    m
}
