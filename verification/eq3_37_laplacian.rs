//! # C5 — Laplacian
//!
//! Source: thesis §3.3, eqs. (3.29) (continuous) and (3.37) (discrete); physics.md §2.4.
//!
//! Goal: the Laplacian `(∇²f)_i = 2 Σ_j V_j (f_i − f_j) F_ij`, `F = (1/r) dW/dr`, reproduces the
//! Laplacian of quadratics, including on the thesis's anisotropic arrays (dx ≠ dy).
//!
//! Setup: interior particle of a regular lattice off its origin (so `f_i − f_j` has linear parts
//! as well), quintic kernel. Fields x², y², xy, x² + y² with Laplacians 2, 2, 0, 4; also a vector
//! field (x², xy), as the viscous term `μ∇²v` uses it.
//!
//! Parameters: h = 1.6·max(dx, dy); square lattice and the die (1e-3 × 4e-4 m), channel (300×33)
//! and Poiseuille (30×70) arrays.
//!
//! Acceptance: |∇²f − exact| / 2 ≤ 2e-3 (0.2 %, acceptance bound), 2 being the scale of the unit
//! quadratics' second derivatives. Expected: ~5e-4 (physics.md: ∇²(x²) = 1.99894 on the square
//! lattice, 1.9988–2.0002 on the thesis arrays), a lattice error of the second moment.

use crate::common::ARRAYS;
use crate::harness::Measurement;
use nalgebra::Vector2;
use swellsph::kernel::QuinticSpline;
use swellsph::lattice::interior_probe;
use swellsph::operators::laplacian_at;
use swellsph::register::Status;

pub fn check() -> Measurement {
    let mut m = Measurement::at_most(0.0, 2e-3, Status::Reproduced);
    type Quadratic = (&'static str, fn(Vector2<f64>) -> f64, f64);
    let fields: [Quadratic; 4] = [
        ("x²", |x| x.x * x.x, 2.0),
        ("y²", |x| x.y * x.y, 2.0),
        ("xy", |x| x.x * x.y, 0.0),
        ("x²+y²", |x| x.norm_squared(), 4.0),
    ];
    let mut worst: f64 = 0.0;
    for a in ARRAYS {
        let (block, i) = interior_probe(QuinticSpline, a.dx, a.dy, a.h(1.6), a.centre());
        let ctx = block.ctx();
        let mut line = format!("{:<28}", a.name);
        for (name, f, exact) in fields {
            let lap = laplacian_at(&ctx, i, &block.sample(f));
            let e = (lap - exact).abs() / 2.0;
            line.push_str(&format!(" {name} {lap:.5}"));
            worst = worst.max(e);
        }
        let v = block.sample(|x| Vector2::new(x.x * x.x, x.x * x.y));
        let lv = laplacian_at(&ctx, i, &v);
        let ev = (lv - Vector2::new(2.0, 0.0)).abs().max() / 2.0;
        line.push_str(&format!(" (x²,xy) ({:.5},{:.1e})", lv.x, lv.y));
        worst = worst.max(ev);
        m.detail(line);
    }
    m.value = worst;
    m
}
