//! Whole-field operators against their per-particle definitions, serial against parallel.
//!
//! The whole-field versions are the fast path used by solvers; `*_at` evaluated one particle at a
//! time in a plain loop is the obviously correct reference. Results must be bit-identical, with 1
//! and with 2 threads, on a jittered, x-periodic cloud (so periodic displacements are exercised).

use nalgebra::{Matrix2, Vector2};
use swellsph::kernel::QuinticSpline;
use swellsph::lattice::{jitter, rectangular, ParticleBlock};
use swellsph::neighbours::Domain;
use swellsph::operators::*;

fn block() -> ParticleBlock<QuinticSpline> {
    let (dx, dy) = (1e-3, 4e-4);
    let mut x = rectangular(0..=59, 0..=24, dx, dy, Vector2::new(0.5 * dx, 0.5 * dy));
    jitter(&mut x, dx, dy, 0.1, 7);
    let domain = Domain::periodic_x(0.0, 0.06);
    for p in &mut x {
        domain.wrap(p);
    }
    let mut b = ParticleBlock::new(QuinticSpline, 1.6e-3, domain, x, dx * dy, 1000.0).unwrap();
    // Non-uniform density, so the ρ factors of the product rule matter.
    for (k, r) in b.rho.iter_mut().enumerate() {
        *r = 1000.0 + (k % 7) as f64;
    }
    b
}

fn with_threads<T: Send>(t: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(t)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn whole_field_equals_per_particle_for_any_thread_count() {
    let b = block();
    let ctx = b.ctx();
    let n = b.x.len();
    let s = b.sample(|x| (40.0 * x.x).sin() + x.y * x.y * 1e3);
    let v = b.sample(|x| Vector2::new(x.y * 10.0, (30.0 * x.x).cos()));
    let t = b.sample(|x| Matrix2::new(x.x, x.y, x.y, -x.x) * 1e3);

    let reference = (
        (0..n).map(|i| gradient_at(&ctx, i, &s)).collect::<Vec<_>>(),
        (0..n).map(|i| gradient_at(&ctx, i, &v)).collect::<Vec<_>>(),
        (0..n)
            .map(|i| div_over_rho_at(&ctx, i, &t))
            .collect::<Vec<_>>(),
        (0..n)
            .map(|i| laplacian_at(&ctx, i, &v))
            .collect::<Vec<_>>(),
        (0..n)
            .map(|i| second_derivative_at(&ctx, i, &s))
            .collect::<Vec<_>>(),
        (0..n)
            .map(|i| number_density_at(&ctx, i))
            .collect::<Vec<_>>(),
    );
    for threads in [1, 2] {
        let got = with_threads(threads, || {
            let mut gs = vec![Vector2::zeros(); n];
            let mut gv = vec![Matrix2::zeros(); n];
            let mut dt = vec![Vector2::zeros(); n];
            let mut lv = vec![Vector2::zeros(); n];
            let mut hs = vec![Matrix2::zeros(); n];
            let mut nd = vec![0.0; n];
            gradient(&ctx, &s, &mut gs);
            gradient(&ctx, &v, &mut gv);
            div_over_rho(&ctx, &t, &mut dt);
            laplacian(&ctx, &v, &mut lv);
            second_derivative(&ctx, &s, &mut hs);
            number_density(&ctx, &mut nd);
            (gs, gv, dt, lv, hs, nd)
        });
        assert_eq!(
            got, reference,
            "whole-field operators differ with {threads} thread(s)"
        );
    }
}

#[test]
fn product_rule_divergence_is_pairwise_antisymmetric() {
    // Σ_i m_i (1/ρ_i)(∇·T)_i = Σ_i Σ_j m_i m_j (T_i/ρ_i² + T_j/ρ_j²) ∇_i W_ij = 0: momentum is
    // conserved exactly by the stress term. Holds to rounding for any field and any cloud.
    let b = block();
    let ctx = b.ctx();
    let t = b.sample(|x| Matrix2::new((50.0 * x.x).sin(), x.y, x.x, (20.0 * x.y).cos()) * 1e4);
    let mut d = vec![Vector2::zeros(); b.x.len()];
    div_over_rho(&ctx, &t, &mut d);
    let total: Vector2<f64> = d.iter().zip(&b.mass).map(|(d, m)| d * *m).sum();
    let scale: f64 = d.iter().zip(&b.mass).map(|(d, m)| d.norm() * m).sum();
    assert!(
        total.norm() <= 1e-12 * scale,
        "net force {total:?} vs scale {scale}"
    );
}
